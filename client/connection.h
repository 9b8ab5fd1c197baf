// The channel to mgserver and per-call contexts carrying the bearer token.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

namespace mg::client {

struct ConnectionOptions {
  std::string server = "127.0.0.1:50051";
  std::string token;
  std::string tls_ca;     // PEM roots; enables TLS
  bool tls = false;       // TLS with the system roots
  double timeout_s = 30;  // unary calls; streams have no deadline
};

class Connection {
 public:
  explicit Connection(const ConnectionOptions& options);
  std::shared_ptr<grpc::Channel> channel() const { return channel_; }
  // A context with the token and, when `deadline`, the unary timeout.
  std::unique_ptr<grpc::ClientContext> Context(bool deadline) const;
  // Waits up to the unary timeout for the channel to connect (a server
  // that is starting or restarting); false when it did not. Streams call it
  // before each try: they have no deadline to wait within.
  bool WaitUntilConnected() const;

 private:
  ConnectionOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
};

}  // namespace mg::client
