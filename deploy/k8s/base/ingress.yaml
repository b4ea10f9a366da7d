# Robots outside the cluster: ingress-nginx as the L7 gRPC balancer (HTTP/2 with TLS on the
# public side), one stream per session balanced over the pods.
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  name: pointcull-classifier
  annotations:
    nginx.ingress.kubernetes.io/backend-protocol: GRPC
    nginx.ingress.kubernetes.io/proxy-read-timeout: "3600"
    nginx.ingress.kubernetes.io/proxy-send-timeout: "3600"
    nginx.ingress.kubernetes.io/proxy-body-size: "0"
spec:
  ingressClassName: nginx
  tls:
    - hosts: [pointcull.example.com]
      secretName: pointcull-tls
  rules:
    - host: pointcull.example.com
      http:
        paths:
          - path: /
            pathType: Prefix
            backend:
              service:
                name: pointcull-classifier
                port: {name: grpc}
