# The MARL-SA learner as a Job: flies drone 0 of room marl over the network, 3 rounds x 2,000
# episodes, relays each round's weights to the drones, then docker/learn.sh draws curves.png; the
# results (curves.png, marl-sa.csv, marl-sa.weights, summary.json) land on the PVC skylane-results.
# learn.sh waits (60 s) for the server's port before starting the learner.
#
# Resources, measured as in server.yaml: skylane-learner peak RSS 13.9 MB, 3.3 s CPU in 22 s
# (0.15 cores: networked, it is paced by the lockstep); the curves (python3 + matplotlib) peak at
# 76 MB RSS, 1.1 s CPU. Request 250m / 96Mi, memory limit 256Mi (the replay memory grows with
# --replay; the default fits).
apiVersion: batch/v1
kind: Job
metadata:
  name: skylane-learner
  labels:
    app.kubernetes.io/name: skylane
    app.kubernetes.io/component: learner
spec:
  backoffLimit: 2
  template:
    metadata:
      labels:
        app.kubernetes.io/name: skylane
        app.kubernetes.io/component: learner
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        fsGroup: 10001
      containers:
        - name: learner
          image: skylane:latest
          imagePullPolicy: IfNotPresent
          command: ["sh", "/opt/skylane/docker/learn.sh",
                    "skylane-learner", "--map", "/opt/skylane/maps/near-grid9.json",
                    "--drones", "3", "--rounds", "3", "--episodes-per-round", "2000",
                    "--seed", "1", "--method", "marl-sa",
                    "--server", "skylane-server:7415", "--room", "marl", "--out", "/results"]
          resources:
            requests:
              cpu: 250m
              memory: 96Mi
            limits:
              memory: 256Mi
          securityContext:
            allowPrivilegeEscalation: false
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: skylane-results
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: skylane-results
  labels:
    app.kubernetes.io/name: skylane
    app.kubernetes.io/component: learner
spec:
  accessModes: ["ReadWriteOnce"]
  resources:
    requests:
      storage: 1Gi
