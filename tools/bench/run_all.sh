#!/usr/bin/env bash
# Reproduces every figure of docs/BENCHMARKS.md in one run: builds the benchmark targets in
# build-bench/ (Release, -j2), runs each benchmark, and writes the figures into docs/BENCHMARKS.md
# (between its results markers) from the result files in build-bench/bench-results/.
#
#   tools/bench/run_all.sh            # the published run (about 10 minutes on 2 cores)
#   QUICK=1 tools/bench/run_all.sh    # a short smoke run (numbers not worth publishing)
#   ONLY="world search" tools/bench/run_all.sh   # a subset: world search paths dqn net train
#
# Needs scripts/setup-bench.sh once (python3-torch, OpenBLAS). Python is Debian's /usr/bin/python3
# (the python3 first on PATH lacks Debian packages). Benchmarks are never part of ctest.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BUILD=${BUILD_DIR:-$ROOT/build-bench}
OUT=${OUT_DIR:-$BUILD/bench-results}
DOC=${DOC:-$ROOT/docs/BENCHMARKS.md}
QUICK=${QUICK:-0}
ONLY=${ONLY:-"world search paths dqn net train"}
PY=/usr/bin/python3
BIN=$BUILD/bin
if [ "$QUICK" = 1 ]; then REPS=1; MINT=0.05; TORCH_SEC=0.2; else REPS=3; MINT=0.3; TORCH_SEC=1.0; fi
mkdir -p "$OUT"
want() { [[ " $ONLY " == *" $1 "* ]]; }

# --- build --------------------------------------------------------------------------------------
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release >"$OUT/cmake.log"
all_targets=$(ninja -C "$BUILD" -t targets all 2>/dev/null || true)
have_target() { grep -q "^$1:" <<<"$all_targets"; }
targets=()
for t in skylane-bench-world skylane-bench-paths skylane-bench-search skylane-bench-dqn \
         skylane-bench-net skylane-server skylane-drone skylane-learner; do
  have_target "$t" && targets+=("$t")
done
echo "run_all: building ${targets[*]}"
cmake --build "$BUILD" -j2 --target "${targets[@]}" >"$OUT/build.log"

# --- machine ------------------------------------------------------------------------------------
$PY - "$OUT/machine.json" "$ROOT" "$ONLY" <<'PY'
import json, os, platform, re, subprocess, sys, datetime
out, root, only = sys.argv[1], sys.argv[2], sys.argv[3]
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
mem = next((l.split(":", 1)[1].strip() for l in open("/proc/meminfo") if l.startswith("MemTotal")), "?")
sh = lambda *c: subprocess.run(c, capture_output=True, text=True, cwd=root).stdout.strip()
m = {"date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
     "commit": sh("git", "rev-parse", "--short", "HEAD"), "cpu": cpu, "nproc": os.cpu_count(),
     "memory": mem, "kernel": platform.release(), "compiler": sh("c++", "--version").splitlines()[0],
     "build": "CMake Release (-O3), no -march flags; Eigen single-threaded",
     "load_before": " ".join(open("/proc/loadavg").read().split()[:3])}
if only.split() != "world search paths dqn net train".split() and os.path.exists(out):
    # A partial rerun: keep the full run's machine record, note the rerun.
    full = json.load(open(out))
    full["reruns"] = (full.get("reruns", "") + f" [{only} at {m['date']}, commit {m['commit']},"
                      f" load {m['load_before']}]").strip()
    m = full
json.dump(m, open(out, "w"))
PY

run() {  # run NAME CMD... : logs the command, stdout to OUT/NAME.out
  local name=$1; shift
  echo "$*" | sed "s#$ROOT/##g" >"$OUT/$name.cmd"
  echo "run_all: $name: $*"
  "$@" >"$OUT/$name.out" 2>"$OUT/$name.err" || { echo "run_all: $name failed (see $OUT/$name.err)"; return 1; }
}
gb_flags() {  # Google Benchmark flags: JSON results, medians of $REPS repetitions
  local f=(--benchmark_out="$OUT/$1.json" --benchmark_out_format=json
           --benchmark_repetitions="$REPS" --benchmark_report_aggregates_only=true)
  [ -n "$MINT" ] && f+=(--benchmark_min_time="$MINT")
  echo "${f[@]}"
}

# --- 2. world, search, shortest paths -----------------------------------------------------------
if want world; then run world "$BIN/skylane-bench-world" $(gb_flags world) || true; fi
if want search && [ -x "$BIN/skylane-bench-search" ]; then
  # One repetition: the 300-drone cases cost up to seconds per step.
  run search "$BIN/skylane-bench-search" $(gb_flags search | sed 's/repetitions=[0-9]*/repetitions=1/') || true
fi
if want paths && [ -x "$BIN/skylane-bench-paths" ]; then
  : >"$OUT/paths.jsonl"
  sizes="43 1000 2000 4000 10000"; [ "$QUICK" = 1 ] && sizes="43 1000"
  echo "skylane-bench-paths --nodes N --method fw|dijkstra --goals 300  (N in $sizes)" >"$OUT/paths.cmd"
  for n in $sizes; do
    for m in dijkstra fw; do
      if [ "$m" = fw ] && [ "$n" -gt 4000 ] && [ "${FW_10K:-0}" != 1 ]; then
        # O(n^3) time and 2 n^2 ints: extrapolated from the largest measured size (FW_10K=1 runs it).
        $PY - "$OUT/paths.jsonl" "$n" <<'PY' >>"$OUT/paths.jsonl"
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if '"fw"' in l]
base = max(rows, key=lambda r: r["nodes"]); n = int(sys.argv[2]); f = n / base["nodes"]
print(json.dumps({"nodes": n, "method": "fw", "goals": 300, "extrapolated": True,
                  "build_ms": base["build_ms"] * f ** 3, "rows_ms": 0.0,
                  "total_ms": base["build_ms"] * f ** 3, "rss_added_mib": n * n * 4 / 2**20,
                  "peak_added_mib": 2 * n * n * 4 / 2**20}))
PY
        continue
      fi
      "$BIN/skylane-bench-paths" --nodes "$n" --method "$m" --goals 300 >>"$OUT/paths.jsonl" || true
    done
  done
fi

# --- 1. DQN vs PyTorch --------------------------------------------------------------------------
if want dqn && [ -x "$BIN/skylane-bench-dqn" ]; then
  "$BIN/skylane-bench-dqn" --dump_states="$OUT" >/dev/null || echo "run_all: dumping states failed"
  run dqn "$BIN/skylane-bench-dqn" $(gb_flags dqn) || true
  : >"$OUT/dqn_torch.jsonl"
  echo "/usr/bin/python3 tools/bench/dqn_torch.py --states MAP.states.json --threads 1 (sets OPENBLAS_NUM_THREADS=1) --seconds $TORCH_SEC --repeats 5 (states from skylane-bench-dqn --dump_states=DIR)" >"$OUT/dqn_torch.cmd"
  for m in near-grid9 aoba43; do
    $PY "$ROOT/tools/bench/dqn_torch.py" --states "$OUT/$m.states.json" --threads 1 \
      --seconds "$TORCH_SEC" --repeats 5 >>"$OUT/dqn_torch.jsonl" || echo "run_all: dqn_torch $m failed"
  done
  # What PyTorch would do with Debian's default reference BLAS (why setup-bench.sh installs OpenBLAS).
  ref=/usr/lib/x86_64-linux-gnu/blas
  if [ -e "$ref/libblas.so.3" ]; then
    LD_LIBRARY_PATH="$ref:/usr/lib/x86_64-linux-gnu/lapack" $PY "$ROOT/tools/bench/dqn_torch.py" \
      --states "$OUT/aoba43.states.json" --threads 1 --seconds "$TORCH_SEC" --repeats 3 \
      >"$OUT/dqn_torch_refblas.jsonl" || true
  fi
fi

# --- 3. network, 4. training (need the server, client and learner) ------------------------------
if want net; then
  : >"$OUT/net.jsonl"; rm -f "$OUT/net.skipped"
  if [ -x "$BIN/skylane-bench-net" ]; then
    run net "$BIN/skylane-bench-net" --quick "$QUICK" --jsonl "$OUT/net.jsonl" || true
  else
    echo "skylane-bench-net was not built (needs the client library client/ and server/)" >"$OUT/net.skipped"
  fi
fi
if want train; then
  : >"$OUT/train.jsonl"; rm -f "$OUT/train.skipped"
  if [ -x "$ROOT/tools/bench/train_bench.sh" ] && [ -x "$BIN/skylane-learner" ]; then
    run train "$ROOT/tools/bench/train_bench.sh" "$BIN" "$OUT/train.jsonl" "$QUICK" || true
  else
    echo "skylane-learner was not built yet (tools/learner/)" >"$OUT/train.skipped"
  fi
fi

# --- report -------------------------------------------------------------------------------------
$PY - "$OUT/machine.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
m["load_after"] = " ".join(open("/proc/loadavg").read().split()[:3])
try:
    import torch
    m["torch"] = f"{torch.__version__}, torch.set_num_threads(1)"
    torch.zeros(8, 8) @ torch.zeros(8, 8)
    m["blas"] = ", ".join(sorted({l.split()[-1] for l in open("/proc/self/maps") if "blas" in l}))
except Exception as e:  # torch missing: the DQN comparison is then not run either
    m["torch"] = f"not available ({e})"
json.dump(m, open(sys.argv[1], "w"))
PY
$PY "$ROOT/tools/bench/report.py" "$OUT" "$DOC"
