// Keeps mg_uploads_in_flight and mg_upload_staging_bytes right for one
// SubmitJob upload on every path out of it (accepted, refused, cancelled).
#pragma once

#include "server/metrics/service_metrics.h"

namespace mg::server {

class UploadInFlight {
 public:
  explicit UploadInFlight(ServiceMetrics* metrics) : metrics_(metrics) {
    metrics_->uploads_in_flight().Increment();
  }
  ~UploadInFlight() {
    metrics_->uploads_in_flight().Decrement();
    metrics_->staging_bytes().Decrement(staged_bytes_);
  }
  UploadInFlight(const UploadInFlight&) = delete;
  UploadInFlight& operator=(const UploadInFlight&) = delete;

  void Staged(double bytes) {
    staged_bytes_ += bytes;
    metrics_->staging_bytes().Increment(bytes);
  }

 private:
  ServiceMetrics* metrics_;
  double staged_bytes_ = 0;
};

}  // namespace mg::server
