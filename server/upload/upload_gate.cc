#include "server/upload/upload_gate.h"

#include <algorithm>
#include <chrono>

#include "server/util/error_reason.h"
namespace mg::server {

UploadGate::Stream::Stream(UploadGate* gate, std::function<void()> cancel)
    : gate_(gate),
      cancel_(std::move(cancel)),
      last_touch_ns_(gate->limits_.now_ns()) {}

UploadGate::Stream::~Stream() { gate_->Release(this); }

void UploadGate::Stream::Touch(size_t bytes) {
  if (bytes > 0) last_touch_ns_.store(gate_->limits_.now_ns());
}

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

StatusOr<std::unique_ptr<UploadGate::Stream>> UploadGate::Open(
    const std::string& tenant, std::function<void()> cancel) {
  std::lock_guard<std::mutex> lock(mu_);
  if (uploads_ >= limits_.max_uploads) {
    return Refusal(
        Reason::kUploadsBusy,
        std::to_string(uploads_) +
            " uploads are in progress, the server's limit "
            "(--max-uploads); retry shortly",
        LimitMetadata("--max-uploads", limits_.max_uploads, uploads_));
  }
  TenantUse& mine = tenants_[tenant];
  if (mine.uploads >= limits_.tenant_max_uploads) {
    const int held = mine.uploads;
    return Refusal(Reason::kTenantUploadsBusy,
                   "this tenant has " + std::to_string(held) +
                       " uploads in progress, the limit per tenant "
                       "(--tenant-max-uploads); finish those first",
                   LimitMetadata("--tenant-max-uploads",
                                 limits_.tenant_max_uploads, held));
  }
  ++mine.uploads;
  ++uploads_;
  std::unique_ptr<Stream> stream(new Stream(this, std::move(cancel)));
  stream->tenant_ = tenant;
  streams_.insert(stream.get());
  return stream;
}

Status UploadGate::Reserve(Stream* stream, int64_t bytes) {
  std::lock_guard<std::mutex> lock(mu_);
  TenantUse& mine = tenants_[stream->tenant_];
  if (mine.staged_bytes + bytes > limits_.tenant_max_staging_bytes) {
    return Refusal(
        Reason::kTenantStagingFull,
        "this tenant's uploads in progress hold " +
            std::to_string(mine.staged_bytes) + " bytes; this one's " +
            std::to_string(bytes) + " would exceed the tenant's " +
            std::to_string(limits_.tenant_max_staging_bytes) +
            " bytes of staging (--tenant-max-staging-bytes); finish those "
            "first",
        LimitMetadata("--tenant-max-staging-bytes",
                      limits_.tenant_max_staging_bytes,
                      mine.staged_bytes + bytes));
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
  mine.staged_bytes += bytes;
  staged_bytes_ += bytes;
  stream->bytes_ += bytes;
  return OkStatus();
}

void UploadGate::Release(Stream* stream) {
  std::lock_guard<std::mutex> lock(mu_);
  streams_.erase(stream);
  --uploads_;
  staged_bytes_ -= stream->bytes_;
  TenantUse& mine = tenants_[stream->tenant_];
  mine.staged_bytes -= stream->bytes_;
  if (--mine.uploads == 0) tenants_.erase(stream->tenant_);
}

void UploadGate::WatchLoop() {
  const int64_t timeout_ns = static_cast<int64_t>(limits_.idle_timeout_s * 1e9);
  // Checked four times per timeout: a stream is dropped within 1.25 x it.
  const auto period = std::chrono::nanoseconds(
      std::clamp<int64_t>(timeout_ns / 4, 1'000'000, 1'000'000'000));
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_cv_.wait_for(lock, period, [this] { return stopping_; })) {
    const int64_t now = limits_.now_ns();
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
