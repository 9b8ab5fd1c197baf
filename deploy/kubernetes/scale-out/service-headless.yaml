# gRPC load balancing that keeps long WatchJob streams alive: a ClusterIP
# Service balances connections, not calls, so every call of a client lands
# on the replica its one HTTP/2 connection reached. This headless Service
# gives clients every replica's address instead; a client with round-robin
# balancing keeps a connection to each and spreads its calls over them, and
# a stream stays on its connection until it ends (the server sends a
# heartbeat event on a quiet WatchJob stream every 20 s, pings idle
# connections every 60 s, and a broken watch resumes with after_seq).
#
#   C++:    grpc::ChannelArguments args;
#           args.SetLoadBalancingPolicyName("round_robin");
#           grpc::CreateCustomChannel(
#               "dns:///mgserve-headless.NAMESPACE.svc.cluster.local:50051",
#               creds, args);
#   Python: grpc.insecure_channel(
#               "dns:///mgserve-headless.NAMESPACE.svc.cluster.local:50051",
#               options=[("grpc.lb_policy_name", "round_robin")])
#   Go:     grpc.Dial("dns:///mgserve-headless.NAMESPACE.svc.cluster.local:50051",
#               grpc.WithDefaultServiceConfig(
#                   `{"loadBalancingConfig": [{"round_robin":{}}]}`))
#
# gRPC re-resolves the name when a connection drops, so replicas that come
# and go (scaledobject.yaml) join and leave the rotation.
apiVersion: v1
kind: Service
metadata:
  name: mgserve-headless
  labels:
    app.kubernetes.io/name: mgserve
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: mgserve
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      appProtocol: kubernetes.io/h2c
    - name: metrics
      port: 9464
      targetPort: metrics
