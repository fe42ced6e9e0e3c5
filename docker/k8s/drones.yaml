# The drones: each replica runs one skylane-drone that claims one free drone of room marl (the
# lowest free index: client/drone_main.cpp without --drone-ids), flies the search module, then the
# frozen DQN copies the learner relays. Drone 0 is the learner's, and a replica that came first
# would take it: the init container waits until the server has a client session (the learner's;
# every drone replica is still in its init container then), read from /metrics.
# replicas = num_drones of room marl (rooms.json) - 1; tests/k8s checks it.
#
# Resources, measured as in server.yaml: skylane-drone peak RSS 7.5 MB, 3.0-3.8 s CPU in 21 s
# (0.14-0.18 cores). Request 200m / 16Mi, memory limit 64Mi (a relayed DQN is at most
# --max-policy-bytes). The init container (python3) is short-lived: 20 MB.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: skylane-drone
  labels:
    app.kubernetes.io/name: skylane
    app.kubernetes.io/component: drone
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: skylane
      app.kubernetes.io/component: drone
  template:
    metadata:
      labels:
        app.kubernetes.io/name: skylane
        app.kubernetes.io/component: drone
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
      initContainers:
        - name: wait-for-learner
          image: skylane:latest
          imagePullPolicy: IfNotPresent
          command: ["python3", "/opt/skylane/docker/k8s/wait_for_learner.py",
                    "--url", "http://skylane-server:9464/metrics",
                    "--metric", "skylane_sessions", "--at-least", "1", "--timeout", "600"]
          resources:
            requests:
              cpu: 50m
              memory: 32Mi
            limits:
              memory: 64Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
      containers:
        - name: drone
          image: skylane:latest
          imagePullPolicy: IfNotPresent
          command: ["skylane-drone", "--host", "skylane-server", "--port", "7415",
                    "--room", "marl", "--drones", "1", "--wait", "60"]
          resources:
            requests:
              cpu: 200m
              memory: 16Mi
            limits:
              memory: 64Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
