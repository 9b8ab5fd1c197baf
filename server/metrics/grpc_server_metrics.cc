#include "server/metrics/grpc_server_metrics.h"

#include <chrono>
#include <utility>

namespace mg::server {

namespace {

namespace gx = grpc::experimental;
using Hook = gx::InterceptionHookPoints;

// Unary calls take milliseconds; uploads, watches and downloads minutes.
const prometheus::Histogram::BucketBoundaries kHandlingBuckets = {
    0.001, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5,
    1,     2.5,   5,    10,    30,   60,  300,  1800};

// grpc_code values as go-grpc-prometheus writes them (Go's codes.Code
// names), by code number.
const char* const kCodeNames[] = {"OK",
                                  "Canceled",
                                  "Unknown",
                                  "InvalidArgument",
                                  "DeadlineExceeded",
                                  "NotFound",
                                  "AlreadyExists",
                                  "PermissionDenied",
                                  "ResourceExhausted",
                                  "FailedPrecondition",
                                  "Aborted",
                                  "OutOfRange",
                                  "Unimplemented",
                                  "Internal",
                                  "Unavailable",
                                  "DataLoss",
                                  "Unauthenticated"};
constexpr int kNumCodes = sizeof(kCodeNames) / sizeof(kCodeNames[0]);

const char* TypeName(bool client_streaming, bool server_streaming) {
  if (client_streaming && server_streaming) return "bidi_stream";
  if (client_streaming) return "client_stream";
  if (server_streaming) return "server_stream";
  return "unary";
}

const char* TypeName(gx::ServerRpcInfo::Type type) {
  using T = gx::ServerRpcInfo::Type;
  return TypeName(type == T::CLIENT_STREAMING || type == T::BIDI_STREAMING,
                  type == T::SERVER_STREAMING || type == T::BIDI_STREAMING);
}

// "/pkg.Service/Method" -> the labels of one method.
prometheus::Labels LabelsOf(const gx::ServerRpcInfo& info) {
  const std::string full = info.method() ? info.method() : "";
  const size_t slash = full.rfind('/');
  std::string service = "unknown", method = full;
  if (slash != std::string::npos && slash > 0) {
    service = full.substr(1, slash - 1);
    method = full.substr(slash + 1);
  }
  return {{"grpc_type", TypeName(info.type())},
          {"grpc_service", service},
          {"grpc_method", method}};
}

class MetricsInterceptor : public gx::Interceptor {
 public:
  MetricsInterceptor(GrpcServerMetrics* metrics, prometheus::Labels labels)
      : metrics_(metrics),
        labels_(std::move(labels)),
        call_(metrics->SeriesFor(labels_)) {}

  void Intercept(gx::InterceptorBatchMethods* m) override {
    if (m->QueryInterceptionHookPoint(Hook::POST_RECV_INITIAL_METADATA)) {
      call_.started.Increment();
    }
    // A failed read (the end of a client stream) has no message.
    if (m->QueryInterceptionHookPoint(Hook::POST_RECV_MESSAGE) &&
        m->GetRecvMessage() != nullptr) {
      call_.received.Increment();
    }
    if (m->QueryInterceptionHookPoint(Hook::PRE_SEND_MESSAGE)) {
      call_.sent.Increment();
    }
    if (m->QueryInterceptionHookPoint(Hook::PRE_SEND_STATUS)) {
      metrics_->handled(labels_, m->GetSendStatus().error_code()).Increment();
      call_.handling.Observe(std::chrono::duration<double>(
                                 std::chrono::steady_clock::now() - start_)
                                 .count());
    }
    m->Proceed();
  }

 private:
  GrpcServerMetrics* metrics_;
  prometheus::Labels labels_;
  GrpcServerMetrics::Call call_;
  std::chrono::steady_clock::time_point start_ =
      std::chrono::steady_clock::now();
};

class MetricsInterceptorFactory : public gx::ServerInterceptorFactoryInterface {
 public:
  explicit MetricsInterceptorFactory(GrpcServerMetrics* metrics)
      : metrics_(metrics) {}
  gx::Interceptor* CreateServerInterceptor(gx::ServerRpcInfo* info) override {
    return new MetricsInterceptor(metrics_, LabelsOf(*info));
  }

 private:
  GrpcServerMetrics* metrics_;
};

}  // namespace

GrpcServerMetrics::GrpcServerMetrics(prometheus::Registry& registry)
    : started_(prometheus::BuildCounter()
                   .Name("grpc_server_started_total")
                   .Help("RPCs started on the server.")
                   .Register(registry)),
      handled_(prometheus::BuildCounter()
                   .Name("grpc_server_handled_total")
                   .Help("RPCs completed on the server, by status code.")
                   .Register(registry)),
      received_(prometheus::BuildCounter()
                    .Name("grpc_server_msg_received_total")
                    .Help("RPC stream messages received on the server.")
                    .Register(registry)),
      sent_(prometheus::BuildCounter()
                .Name("grpc_server_msg_sent_total")
                .Help("gRPC stream messages sent by the server.")
                .Register(registry)),
      handling_(prometheus::BuildHistogram()
                    .Name("grpc_server_handling_seconds")
                    .Help("Time from an RPC's start to its status on the "
                          "server.")
                    .Register(registry)) {}

void GrpcServerMetrics::AddService(
    const google::protobuf::ServiceDescriptor& service) {
  for (int i = 0; i < service.method_count(); ++i) {
    const google::protobuf::MethodDescriptor& m = *service.method(i);
    const prometheus::Labels labels = {
        {"grpc_type", TypeName(m.client_streaming(), m.server_streaming())},
        {"grpc_service", service.full_name()},
        {"grpc_method", m.name()}};
    SeriesFor(labels);
    handled(labels, 0);
  }
}

GrpcServerMetrics::Call GrpcServerMetrics::SeriesFor(
    const prometheus::Labels& labels) {
  return {started_.Add(labels), received_.Add(labels), sent_.Add(labels),
          handling_.Add(labels, kHandlingBuckets)};
}

prometheus::Counter& GrpcServerMetrics::handled(prometheus::Labels labels,
                                                int code) {
  labels["grpc_code"] =
      code >= 0 && code < kNumCodes ? kCodeNames[code] : kCodeNames[2];
  return handled_.Add(labels);
}

std::unique_ptr<gx::ServerInterceptorFactoryInterface>
GrpcServerMetrics::InterceptorFactory() {
  return std::make_unique<MetricsInterceptorFactory>(this);
}

}  // namespace mg::server
