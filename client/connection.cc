#include "client/connection.h"

#include <chrono>
#include <fstream>
#include <sstream>

namespace mg::client {

namespace {

constexpr int kMaxMessageBytes = 8 << 20;
// While a call is open (a quiet watch), ping every 30 s so that idle-timeout
// middleboxes keep the connection; the server allows pings this often
// (server/app/server_app.cc).
constexpr int kKeepaliveTimeMs = 30'000;
constexpr int kKeepaliveTimeoutMs = 10'000;

// gRPC retries the idempotent calls on UNAVAILABLE (server restarting,
// replica draining, connection refused) with exponential, jittered backoff
// (up to 0.5 s, 1 s, 2 s, 4 s: 5 attempts, gRPC's maximum). Streams are retried
// until their first message; a broken watch resumes with after_seq
// (client/commands.cc). SubmitJob is not listed: mgclient retries it itself
// under its idempotency key.
constexpr char kRetryServiceConfig[] = R"json({
  "methodConfig": [{
    "name": [
      {"service": "materialgan.v1.MaterialGan", "method": "GetJob"},
      {"service": "materialgan.v1.MaterialGan", "method": "ListJobs"},
      {"service": "materialgan.v1.MaterialGan", "method": "WatchJob"},
      {"service": "materialgan.v1.MaterialGan", "method": "CancelJob"},
      {"service": "materialgan.v1.MaterialGan", "method": "DownloadResults"},
      {"service": "materialgan.v1.MaterialGan", "method": "GetServerInfo"}
    ],
    "retryPolicy": {
      "maxAttempts": 5,
      "initialBackoff": "0.5s",
      "maxBackoff": "5s",
      "backoffMultiplier": 2,
      "retryableStatusCodes": ["UNAVAILABLE"]
    }
  }]
})json";

}  // namespace

Connection::Connection(const ConnectionOptions& options) : options_(options) {
  std::shared_ptr<grpc::ChannelCredentials> creds;
  if (!options.tls_ca.empty() || options.tls) {
    grpc::SslCredentialsOptions ssl;
    if (!options.tls_ca.empty()) {
      std::ifstream in(options.tls_ca);
      std::ostringstream pem;
      pem << in.rdbuf();
      ssl.pem_root_certs = pem.str();
    }
    creds = grpc::SslCredentials(ssl);
  } else {
    creds = grpc::InsecureChannelCredentials();
  }
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(kMaxMessageBytes);
  args.SetServiceConfigJSON(kRetryServiceConfig);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, kKeepaliveTimeMs);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, kKeepaliveTimeoutMs);
  channel_ = grpc::CreateCustomChannel(options.server, creds, args);
}

bool Connection::WaitUntilConnected() const {
  return channel_->WaitForConnected(
      std::chrono::system_clock::now() +
      std::chrono::milliseconds(
          static_cast<int64_t>(options_.timeout_s * 1000)));
}

std::unique_ptr<grpc::ClientContext> Connection::Context(bool deadline) const {
  auto ctx = std::make_unique<grpc::ClientContext>();
  if (!options_.token.empty()) {
    ctx->AddMetadata("authorization", "Bearer " + options_.token);
  }
  if (deadline) {
    // Within the deadline, a call waits for a server that is (re)starting
    // instead of failing at the first refused connection; the channel
    // reconnects with exponential backoff.
    ctx->set_wait_for_ready(true);
    ctx->set_deadline(std::chrono::system_clock::now() +
                      std::chrono::milliseconds(
                          static_cast<int64_t>(options_.timeout_s * 1000)));
  }
  return ctx;
}

}  // namespace mg::client
