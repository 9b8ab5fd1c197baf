#include "client/info_command.h"

#include <iostream>
#include <sstream>

#include "client/error_output.h"
#include "client/exit_codes.h"
#include "client/job_format.h"
#include "client/output.h"
#include "materialgan/v1/materialgan.grpc.pb.h"

namespace mg::client {

namespace {

std::string Bytes(int64_t n) {
  std::ostringstream s;
  if (n >= (int64_t{1} << 30) && n % (int64_t{1} << 30) == 0) {
    s << (n >> 30) << " GiB";
  } else if (n >= (1 << 20) && n % (1 << 20) == 0) {
    s << (n >> 20) << " MiB";
  } else {
    s << n << " bytes";
  }
  return s.str();
}

// A quota's figure, or "no limit" for 0.
std::string Limit(int64_t limit, const std::string& shown) {
  return limit > 0 ? shown : "no limit";
}

std::string Describe(const pb::ServerInfo& info) {
  std::ostringstream s;
  s << "version: " << info.version() << "\n";
  if (!info.replica().empty()) s << "replica: " << info.replica() << "\n";
  s << "store: " << info.store() << "\ndevice: " << info.device() << "\n";
  s << "methods:";
  for (int m : info.methods()) s << " " << pb::Method_Name(pb::Method(m));
  s << "\ninit modes:";
  for (int m : info.init_modes()) {
    s << " " << pb::InitMode_Name(pb::InitMode(m));
  }
  s << "\n";
  if (info.model_files().empty()) {
    s << "model: none (per-pixel only)\n";
  } else {
    s << "model: " << info.model_hash() << "\n";
    for (const pb::ModelFile& f : info.model_files()) {
      s << "  " << f.name() << "  " << f.size() << " bytes  sha256 "
        << f.sha256() << "\n";
    }
  }
  const pb::ServerLimits& l = info.limits();
  s << "limits:\n"
    << "  images per job: " << l.max_images() << "\n"
    << "  upload: " << Bytes(l.max_upload_bytes()) << " (one file at most "
    << Bytes(l.max_file_bytes()) << ")\n"
    << "  pixels per photo: " << l.max_pixels() << "\n"
    << "  resolutions:";
  for (int r : l.resolutions()) s << " " << r;
  s << "\n  iterations: " << l.max_iterations() << "\n"
    << "  time budget: "
    << (l.max_time_budget_s() > 0 ? FormatDuration(l.max_time_budget_s())
                                  : "no limit")
    << "\n  holdout: " << l.max_holdout() << "\n"
    << "  turntable frames: " << l.max_turntable_frames() << "\n"
    << "  label: " << l.max_label_bytes() << " bytes\n"
    << "  idempotency key: " << l.max_idempotency_key_bytes() << " bytes\n";
  if (l.max_job_memory_bytes() > 0) {
    s << "  job memory: " << Bytes(l.max_job_memory_bytes()) << "\n";
  }
  const pb::TenantQuota& q = info.quota();
  s << "quota of tenant " << q.tenant() << ":\n"
    << "  active jobs: " << q.active_jobs() << " of "
    << Limit(q.max_active_jobs(), std::to_string(q.max_active_jobs())) << "\n"
    << "  stored: " << Bytes(q.stored_bytes()) << " of "
    << Limit(q.max_stored_bytes(), Bytes(q.max_stored_bytes())) << "\n"
    << "  uploads at once: " << q.max_uploads() << ", staging "
    << Bytes(q.max_staging_bytes()) << "\n"
    << "  watchers: " << q.max_watchers() << " (" << q.max_watchers_per_job()
    << " per job)\n";
  const pb::QueueLimits& queue = info.queue();
  s << "queue: " << queue.queued_jobs() << " queued of "
    << queue.max_queued_jobs() << ", " << queue.workers()
    << " worker(s); uploads at once " << queue.max_uploads() << ", staging "
    << Bytes(queue.max_staging_bytes()) << "\n";
  return s.str();
}

}  // namespace

int Info(const Connection& c, bool json) {
  auto stub = pb::MaterialGan::NewStub(c.channel());
  auto ctx = c.Context(true);
  pb::ServerInfo info;
  grpc::Status s =
      stub->GetServerInfo(ctx.get(), pb::GetServerInfoRequest(), &info);
  if (!s.ok()) return FailedCall(s, "info", json);
  std::cout << (json ? ToJsonLine(info) + "\n" : Describe(info));
  return kExitOk;
}

}  // namespace mg::client
