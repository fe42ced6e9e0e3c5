# The stepping server: one pod (rooms live in its memory; a room's learner and drones must meet on
# the same server, so one replica and Recreate: never two servers behind the Service at once).
# Probes and the Prometheus scrape on the metrics port (9464, --metrics-port: it serves only
# /healthz, /readyz, /metrics, so browser viewers on the HTTP port 7416 cannot use up the
# connections a probe needs): liveness GET /healthz (the event loop answers), readiness GET
# /readyz (maps loaded, accepting, not draining), with Kubernetes' defaults written out (period
# 10 s, timeout 1 s, failure threshold 3: /healthz is answered on the event loop from no I/O, so
# 1 s is ample, and 30 s of silence is a hung loop). SIGTERM drains: running episodes finish for up
# to --drain-seconds 30, clients get a goodbye, exit 0; terminationGracePeriodSeconds 45 covers
# the drain plus 15 s for the goodbyes and the exit before the kubelet's SIGKILL.
#
# Resources, measured here (2 shared cores, /usr/bin/time -v, the compose demo's load: room marl,
# the learner and 2 drones at full lockstep speed, 3 x 2,000 MARL-SA episodes over loopback):
# skylane-server peak RSS 8.8 MB, 7.3 s CPU in 23 s (0.32 cores). Request 300m / 32Mi; a memory
# limit of 128Mi (rooms and viewers grow it; --max-buffered-bytes and the queue limits bound the
# rest); no CPU limit (throttling a lockstep server stalls every client of the room).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: skylane-server
  labels:
    app.kubernetes.io/name: skylane
    app.kubernetes.io/component: server
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels:
      app.kubernetes.io/name: skylane
      app.kubernetes.io/component: server
  template:
    metadata:
      labels:
        app.kubernetes.io/name: skylane
        app.kubernetes.io/component: server
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      terminationGracePeriodSeconds: 45
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
      containers:
        - name: server
          image: skylane:latest
          imagePullPolicy: IfNotPresent
          command: ["skylane-server", "--host", "0.0.0.0", "--port", "7415",
                    "--config", "/etc/skylane/rooms.json", "--maps-dir", "/opt/skylane/maps",
                    "--http-host", "0.0.0.0", "--http-port", "7416",
                    "--metrics-host", "0.0.0.0", "--metrics-port", "9464",
                    "--drain-seconds", "30"]
          ports:
            - name: skylane
              containerPort: 7415
              protocol: TCP
            - name: http
              containerPort: 7416
              protocol: TCP
            - name: metrics
              containerPort: 9464
              protocol: TCP
          livenessProbe:
            httpGet:
              path: /healthz
              port: metrics
            periodSeconds: 10
            timeoutSeconds: 1
            failureThreshold: 3
          readinessProbe:
            httpGet:
              path: /readyz
              port: metrics
            periodSeconds: 10
            timeoutSeconds: 1
            failureThreshold: 3
          resources:
            requests:
              cpu: 300m
              memory: 32Mi
            limits:
              memory: 128Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: rooms
              mountPath: /etc/skylane
              readOnly: true
      volumes:
        - name: rooms
          configMap:
            name: skylane-rooms
---
apiVersion: v1
kind: Service
metadata:
  name: skylane-server
  labels:
    app.kubernetes.io/name: skylane
    app.kubernetes.io/component: server
spec:
  selector:
    app.kubernetes.io/name: skylane
    app.kubernetes.io/component: server
  ports:
    - name: skylane
      port: 7415
      targetPort: skylane
      protocol: TCP
    - name: http
      port: 7416
      targetPort: http
      protocol: TCP
    - name: metrics
      port: 9464
      targetPort: metrics
      protocol: TCP
