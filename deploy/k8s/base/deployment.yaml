# The classifier replicas: stateless, any replica takes any session (robots resume with their
# threshold). SIGTERM drains: sessions answer what they hold and are told to reconnect elsewhere.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: pointcull-classifier
  labels: {app.kubernetes.io/name: pointcull-classifier}
spec:
  replicas: 3
  selector:
    matchLabels: {app.kubernetes.io/name: pointcull-classifier}
  strategy:
    rollingUpdate: {maxSurge: 1, maxUnavailable: 0}
  template:
    metadata:
      labels: {app.kubernetes.io/name: pointcull-classifier}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      # > preStop sleep + POINTCULL_SHUTDOWN_GRACE: the drain finishes before the kubelet's SIGKILL.
      terminationGracePeriodSeconds: 40
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: classifier
          # A release tag, never :latest (CHANGELOG.md; the image carries it as an OCI label).
          image: pointcull-server:0.2.0
          imagePullPolicy: IfNotPresent
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          envFrom:
            - configMapRef: {name: pointcull-settings}
          env:
            - name: POINTCULL_REPLICA_ID
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
            - name: POINTCULL_WORKERS
              value: "2"
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9464}
          readinessProbe:
            grpc: {port: 50051, service: pointcull.v1.ClassifierService}
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            grpc: {port: 50051}
            initialDelaySeconds: 10
            periodSeconds: 10
            failureThreshold: 3
          lifecycle:
            # Endpoints stop listing the pod before it drains, so no new session lands on it.
            preStop:
              exec: {command: ["/bin/sleep", "5"]}
          resources:
            requests: {cpu: "1", memory: 512Mi}
            limits: {cpu: "2", memory: 1Gi}
          volumeMounts:
            - {name: model, mountPath: /models, readOnly: true}
            # The only place the server writes: libsvm reads a model from a file, so loading one
            # goes through /tmp.
            - {name: tmp, mountPath: /tmp}
      volumes:
        - name: model
          configMap: {name: pointcull-model, optional: true}
        - name: tmp
          emptyDir: {medium: Memory, sizeLimit: 64Mi}
