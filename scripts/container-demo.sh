#!/usr/bin/env bash
# Builds the skylane image and runs the compose demo with podman, from a fresh clone of a Debian 12
# machine with no Docker engine and no container registry (run as root, or with sudo):
#   1. apt-get installs podman runc podman-compose debootstrap if missing;
#   2. writes a containers.conf (named by CONTAINERS_CONF) with no default ulimits and runc as the
#      runtime (crun fails on machines where setrlimit is not permitted or cgroups are hybrid);
#   3. makes the base images debian:bookworm and debian:bookworm-slim from Debian's own packages
#      (debootstrap --variant=minbase bookworm, then podman import), unless they exist;
#   4. podman build --pull=never -f docker/Dockerfile -t skylane:latest .
#   5. podman-compose -f docker/docker-compose.yml up --exit-code-from learner (ends by itself when
#      the learner is done), then down;
#   6. checks the results volume: curves.png, marl-sa.csv, marl-sa.weights, summary.json.
# Environment: SKYLANE_DRONE_REPLICAS (drone replicas, default 2), SKYLANE_REBUILD=1 (build the
# image even if skylane:latest exists), SKYLANE_RESULTS (copy the results volume there; default
# results/container-demo), DEBIAN_MIRROR (default http://deb.debian.org/debian).
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
say() { echo "== container-demo: $*"; }
t_start=$(date +%s)
elapsed() { echo "$(($(date +%s) - $1)) s"; }

# 1. the tools
missing=()
for p in podman runc podman-compose debootstrap; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  say "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  # with recommends: netavark and aardvark-dns (service names resolve), fuse-overlayfs, uidmap
  $SUDO apt-get install -y -q "${missing[@]}"
fi

# 2. the engine settings
if [ -z "${CONTAINERS_CONF:-}" ]; then
  export CONTAINERS_CONF="${XDG_CONFIG_HOME:-$HOME/.config}/skylane/containers.conf"
  mkdir -p "$(dirname "$CONTAINERS_CONF")"
  cat >"$CONTAINERS_CONF" <<'CONF'
# written by skylane's scripts/container-demo.sh
[containers]
default_ulimits = []

[engine]
runtime = "runc"
CONF
fi
say "engine settings: CONTAINERS_CONF=$CONTAINERS_CONF"
PODMAN=($SUDO env CONTAINERS_CONF="$CONTAINERS_CONF" podman)

# 3. the base images, from Debian's packages (no registry is pulled from)
if ! "${PODMAN[@]}" image exists debian:bookworm; then
  t=$(date +%s)
  root=$(mktemp -d /tmp/skylane-bookworm.XXXXXX)
  say "debootstrap --variant=minbase bookworm $root"
  $SUDO debootstrap --variant=minbase bookworm "$root" "${DEBIAN_MIRROR:-http://deb.debian.org/debian}" \
    >"$root.log" 2>&1 || { tail -20 "$root.log"; exit 1; }
  $SUDO tar -C "$root" -c . | "${PODMAN[@]}" import - localhost/bookworm-min
  "${PODMAN[@]}" tag localhost/bookworm-min debian:bookworm
  $SUDO rm -rf "$root" "$root.log"
  say "base image made in $(elapsed "$t")"
fi
if ! "${PODMAN[@]}" image exists debian:bookworm-slim; then
  "${PODMAN[@]}" tag debian:bookworm debian:bookworm-slim
fi

# 4. the image
if [ "${SKYLANE_REBUILD:-0}" = 1 ] || ! "${PODMAN[@]}" image exists skylane:latest; then
  t=$(date +%s)
  say "podman build --pull=never -f docker/Dockerfile -t skylane:latest ."
  "${PODMAN[@]}" build --pull=never -f docker/Dockerfile -t skylane:latest .
  say "image built in $(elapsed "$t")"
fi
"${PODMAN[@]}" images --format '   {{.Repository}}:{{.Tag}} {{.Size}}' | grep -E 'skylane|debian|<none>' || true

# 5. the topology: up returns when the learner exits, with its status
COMPOSE=($SUDO env CONTAINERS_CONF="$CONTAINERS_CONF"
         SKYLANE_DRONE_REPLICAS="${SKYLANE_DRONE_REPLICAS:-2}"  # sudo would drop it
         podman-compose -f docker/docker-compose.yml)
"${COMPOSE[@]}" down -v >/dev/null 2>&1 || true  # a previous run's containers and results
t=$(date +%s)
say "podman-compose -f docker/docker-compose.yml up --exit-code-from learner"
set +e
"${COMPOSE[@]}" up --no-build --exit-code-from learner
status=$?
set -e
say "up returned $status after $(elapsed "$t")"

# 6. the results volume (the project is named after the compose file's folder: docker)
vol=$("${PODMAN[@]}" volume inspect docker_results --format '{{.Mountpoint}}')
dest=${SKYLANE_RESULTS:-results/container-demo}
mkdir -p "$dest"
$SUDO cp -r "$vol"/. "$dest"/
"${COMPOSE[@]}" down >/dev/null 2>&1 || true
ok=1
for f in curves.png marl-sa.csv marl-sa.weights summary.json; do
  if [ -s "$dest/$f" ]; then echo "   $dest/$f"; else echo "   MISSING: $f"; ok=0; fi
done
[ "$status" -eq 0 ] || { say "FAIL: up returned $status"; exit 1; }
[ "$ok" -eq 1 ] || { say "FAIL: the results volume lacks files"; exit 1; }
say "done in $(elapsed "$t_start"); results in $dest"
