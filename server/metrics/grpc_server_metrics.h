// The gRPC server metrics as go-grpc-prometheus names them, so that stock
// gRPC dashboards and alerts work: grpc_server_started_total,
// grpc_server_handled_total (with grpc_code), grpc_server_msg_received_total,
// grpc_server_msg_sent_total and the grpc_server_handling_seconds histogram,
// labelled grpc_type, grpc_service, grpc_method. A server interceptor feeds
// them for every call of every service (health and reflection too).
#pragma once

#include <google/protobuf/descriptor.h>
#include <grpcpp/support/server_interceptor.h>
#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <memory>
#include <string>

namespace mg::server {

class GrpcServerMetrics {
 public:
  explicit GrpcServerMetrics(prometheus::Registry& registry);

  // Every method of `service` at zero (handled with code OK), so that the
  // series exist from the first scrape.
  void AddService(const google::protobuf::ServiceDescriptor& service);

  // For ServerBuilder::experimental().SetInterceptorCreators.
  std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
  InterceptorFactory();

  // The series of one method (labels grpc_type: unary, client_stream,
  // server_stream or bidi_stream; grpc_service; grpc_method).
  struct Call {
    prometheus::Counter& started;
    prometheus::Counter& received;
    prometheus::Counter& sent;
    prometheus::Histogram& handling;
  };
  Call SeriesFor(const prometheus::Labels& labels);
  // grpc_server_handled_total of one method and status code.
  prometheus::Counter& handled(prometheus::Labels labels, int code);

 private:
  prometheus::Family<prometheus::Counter>& started_;
  prometheus::Family<prometheus::Counter>& handled_;
  prometheus::Family<prometheus::Counter>& received_;
  prometheus::Family<prometheus::Counter>& sent_;
  prometheus::Family<prometheus::Histogram>& handling_;
};

}  // namespace mg::server
