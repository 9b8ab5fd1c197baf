#include "server/upload/upload_gate.h"

#include <algorithm>
#include <chrono>

#include "server/util/error_reason.h"
namespace mg::server {

namespace {

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

UploadGate::Stream::Stream(UploadGate* gate, std::function<void()> cancel)
    : gate_(gate), cancel_(std::move(cancel)), last_touch_ns_(NowNs()) {}

UploadGate::Stream::~Stream() { gate_->Release(this); }

void UploadGate::Stream::Touch() { last_touch_ns_.store(NowNs()); }

UploadGate::UploadGate(const Limits& limits) : limits_(limits) {
  watcher_ = std::thread([this] { WatchLoop(); });
}

UploadGate::~UploadGate() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  stop_cv_.notify_all();
  watcher_.join();
}

std::unique_ptr<UploadGate::Stream> UploadGate::Watch(
    std::function<void()> cancel) {
  std::unique_ptr<Stream> stream(new Stream(this, std::move(cancel)));
  std::lock_guard<std::mutex> lock(mu_);
  streams_.insert(stream.get());
  return stream;
}

Status UploadGate::Reserve(Stream* stream, const std::string& tenant,
                           int64_t bytes) {
  std::lock_guard<std::mutex> lock(mu_);
  if (uploads_ >= limits_.max_uploads) {
    return Refusal(
        Reason::kUploadsBusy,
        std::to_string(uploads_) +
            " uploads are in progress, the server's limit "
            "(--max-uploads); retry shortly",
        LimitMetadata("--max-uploads", limits_.max_uploads, uploads_));
  }
  int& mine = tenant_uploads_[tenant];
  if (mine >= limits_.tenant_max_uploads) {
    return Refusal(Reason::kTenantUploadsBusy,
                   "this tenant has " + std::to_string(mine) +
                       " uploads in progress, the limit per tenant "
                       "(--tenant-max-uploads); finish those first",
                   LimitMetadata("--tenant-max-uploads",
                                 limits_.tenant_max_uploads, mine));
  }
  if (staged_bytes_ + bytes > limits_.max_staging_bytes) {
    return Refusal(
        Reason::kStagingFull,
        "uploads in progress hold " + std::to_string(staged_bytes_) +
            " bytes; this one's " + std::to_string(bytes) +
            " would exceed the " + std::to_string(limits_.max_staging_bytes) +
            " bytes of staging (--max-staging-bytes); retry shortly",
        LimitMetadata("--max-staging-bytes", limits_.max_staging_bytes,
                      staged_bytes_ + bytes));
  }
  ++mine;
  ++uploads_;
  staged_bytes_ += bytes;
  stream->tenant_ = tenant;
  stream->bytes_ = bytes;
  stream->reserved_ = true;
  return OkStatus();
}

void UploadGate::Release(Stream* stream) {
  std::lock_guard<std::mutex> lock(mu_);
  streams_.erase(stream);
  if (!stream->reserved_) return;
  --uploads_;
  staged_bytes_ -= stream->bytes_;
  if (--tenant_uploads_[stream->tenant_] == 0) {
    tenant_uploads_.erase(stream->tenant_);
  }
}

void UploadGate::WatchLoop() {
  const int64_t timeout_ns = static_cast<int64_t>(limits_.idle_timeout_s * 1e9);
  // Checked four times per timeout: a stream is dropped within 1.25 x it.
  const auto period = std::chrono::nanoseconds(
      std::clamp<int64_t>(timeout_ns / 4, 1'000'000, 1'000'000'000));
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_cv_.wait_for(lock, period, [this] { return stopping_; })) {
    const int64_t now = NowNs();
    for (Stream* s : streams_) {
      if (!s->timed_out_ && !s->received_ &&
          now - s->last_touch_ns_.load() > timeout_ns) {
        s->timed_out_ = true;
        s->cancel_();  // under mu_: the stream cannot be destroyed meanwhile
      }
    }
  }
}

}  // namespace mg::server
