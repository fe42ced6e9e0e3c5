# skylane on Kubernetes (kustomize base): `kubectl apply -k docker/k8s` (or `kubectl kustomize
# docker/k8s` to see the objects). The server (Deployment + Service), the drones (Deployment, each
# replica claims one free drone of room marl), the MARL-SA learner (Job, results on a PVC), and the
# rooms (ConfigMap from rooms.json: the server's --config). The image is skylane:latest, built from
# docker/Dockerfile (scripts/container-demo.sh builds it with podman); override it with an overlay's
# `images:`. Validated offline by tests/k8s (rendered, loaded into the Kubernetes API models, every
# command checked against the binaries' --help, probes against real paths and ports); never applied
# to a cluster here (docs/OPERATIONS.md).
#
# Room marl has 3 drones: the learner flies drone 0 and the 2 drone replicas one each. To scale
# the fleet, change `num_drones` in rooms.json and `replicas` in drones.yaml together
# (num_drones = 1 + replicas); tests/k8s checks that they agree.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - server.yaml
  - drones.yaml
  - learner.yaml
configMapGenerator:
  - name: skylane-rooms
    files:
      - rooms.json
