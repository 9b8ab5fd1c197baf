#include "server/api/service_impl.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/io/capture_io.h"
#include "core/io/image_io.h"
#include "server/api/grpc_status.h"
#include "server/jobs/cache_key.h"
#include "server/jobs/job_options.h"
#include "server/jobs/job_paths.h"
#include "server/upload/image_header.h"
#include "server/upload/upload_receiver.h"
#include "server/util/clock.h"
#include "server/util/files.h"

namespace mg::server {

namespace fs = std::filesystem;

namespace {

constexpr size_t kDownloadChunk = 1 << 20;
constexpr int kDefaultPageSize = 50, kMaxPageSize = 500;

}  // namespace

std::string NewJobId() {
  static std::mutex mu;
  static std::mt19937_64 rng{std::random_device{}()};
  std::lock_guard<std::mutex> lock(mu);
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx",
                static_cast<unsigned long long>(rng()));
  return buf;
}

template <typename Body>
grpc::Status MaterialGanService::Handle(const char* method,
                                        grpc::ServerContext* ctx, Body&& body) {
  Status s;
  StatusOr<std::string> tenant = d_.auth->Authenticate(*ctx);
  if (!tenant.ok()) {
    s = tenant.status();
  } else {
    s = body(*tenant);
  }
  d_.metrics->grpc_requests(method, StatusCodeName(s.code())).Increment();
  if (!s.ok() && s.code() != StatusCode::kCancelled) {
    spdlog::info("{} -> {}", method, s.ToString());
  }
  return ToGrpc(s);
}

StatusOr<JobRecord> MaterialGanService::OwnedJob(const std::string& tenant,
                                                 const std::string& id) {
  if (id.empty()) return InvalidArgumentError("job id is empty");
  MG_ASSIGN_OR_RETURN(JobRecord r, d_.store->Get(id));
  if (r.tenant != tenant) {
    return Status(StatusCode::kPermissionDenied,
                  "job " + id + " belongs to another tenant");
  }
  return r;
}

grpc::Status MaterialGanService::SubmitJob(
    grpc::ServerContext* ctx, grpc::ServerReader<pb::SubmitJobRequest>* reader,
    pb::Job* reply) {
  return Handle("SubmitJob", ctx, [&](const std::string& tenant) {
    return Submit(ctx, reader, tenant, reply);
  });
}

Status MaterialGanService::ValidateRegisteredCapture(const std::string& dir,
                                                     int num_images) {
  MG_RETURN_IF_ERROR(LoadLighting(dir, num_images).status());
  // One photo at a time: a full decode proves the file is intact while
  // holding at most one image in memory.
  std::vector<std::string> images;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (HasImageExtension(entry.path().filename().string())) {
      images.push_back(entry.path().string());
    }
  }
  std::sort(images.begin(), images.end());
  for (const std::string& path : images) {
    MG_ASSIGN_OR_RETURN(ImageDims dims, ReadImageDims(path));
    if (dims.width != dims.height) {
      return InvalidArgumentError(
          "image " + fs::path(path).filename().string() + " is " +
          std::to_string(dims.width) + "x" + std::to_string(dims.height) +
          ": registered captures are square crops");
    }
    Status decoded = ReadImageRgb(path).status();
    if (!decoded.ok()) {
      return InvalidArgumentError("image " +
                                  fs::path(path).filename().string() +
                                  " cannot be decoded: " + decoded.message());
    }
  }
  return OkStatus();
}

Status MaterialGanService::Submit(
    grpc::ServerContext* ctx, grpc::ServerReader<pb::SubmitJobRequest>* reader,
    const std::string& tenant, pb::Job* reply) {
  pb::SubmitJobRequest request;
  if (!reader->Read(&request) || !request.has_header()) {
    return InvalidArgumentError(
        "the first SubmitJob message must be the header");
  }
  const pb::SubmitHeader header = request.header();
  MG_RETURN_IF_ERROR(ValidateJobOptions(header.options()));
  if (NeedsModel(header.options()) && d_.model_fingerprint.empty()) {
    return FailedPreconditionError(
        "method materialgan needs a model and this server has none (start "
        "mgserver with --model); or submit with method perpixel");
  }
  if (!header.idempotency_key().empty()) {
    MG_ASSIGN_OR_RETURN(auto existing, d_.store->FindByIdempotencyKey(
                                           tenant, header.idempotency_key()));
    if (existing) {
      *reply = existing->job;
      d_.scheduler->Decorate(reply);
      return OkStatus();
    }
  }

  const std::string id = NewJobId();
  const std::string staging = StagingDirFor(d_.config->data_dir, id);
  UploadLimits limits{d_.config->max_images, d_.config->max_upload_bytes,
                      d_.config->max_pixels};
  UploadReceiver upload(header, staging, limits);
  MG_RETURN_IF_ERROR(upload.CheckHeader());
  MG_RETURN_IF_ERROR(
      d_.scheduler->CheckCapacity(tenant, upload.declared_bytes()));

  // From here on the staging folder is removed on every error path.
  struct Cleanup {
    std::string dir;
    ~Cleanup() {
      if (!dir.empty()) RemoveTree(dir);
    }
  } cleanup{staging};
  MG_RETURN_IF_ERROR(upload.Open());
  while (reader->Read(&request)) {
    if (!request.has_chunk()) {
      return InvalidArgumentError("only one header per SubmitJob stream");
    }
    d_.metrics->upload_bytes().Increment(
        static_cast<double>(request.chunk().data().size()));
    MG_RETURN_IF_ERROR(upload.Write(request.chunk()));
  }
  if (ctx->IsCancelled()) return CancelledError("upload cancelled by client");
  MG_RETURN_IF_ERROR(upload.Finish());
  if (!header.has_raw_photos()) {
    MG_RETURN_IF_ERROR(ValidateRegisteredCapture(staging, upload.num_images()));
  }

  JobRecord r;
  r.tenant = tenant;
  r.idempotency_key = header.idempotency_key();
  r.raw_photos = header.raw_photos();
  pb::Job& job = r.job;
  job.set_id(id);
  job.set_state(pb::QUEUED);
  *job.mutable_options() = NormalizeJobOptions(header.options());
  job.set_label(header.label());
  job.set_num_images(upload.num_images());
  job.set_input_bytes(upload.received_bytes());
  job.set_created_unix_ms(NowUnixMs());
  job.set_raw_photos(header.has_raw_photos());
  r.cache_key = CacheKey(r, upload.ContentHash(), d_.model_fingerprint);

  const JobPaths paths = PathsFor(d_.config->data_dir, id);
  MG_RETURN_IF_ERROR(MakeDirs(paths.dir));
  MG_RETURN_IF_ERROR(DurableRename(staging, paths.input));
  cleanup.dir = paths.dir;  // until the record commits

  MG_ASSIGN_OR_RETURN(auto cached,
                      d_.store->FindSucceeded(tenant, r.cache_key));
  if (cached) {
    const std::string from =
        PathsFor(d_.config->data_dir, cached->job.id()).output;
    if (fs::exists(from) && LinkOrCopyTree(from, paths.output).ok()) {
      job.set_state(pb::SUCCEEDED);
      job.set_from_cache(true);
      job.set_summary_json(cached->job.summary_json());
      job.set_started_unix_ms(job.created_unix_ms());
      job.set_finished_unix_ms(job.created_unix_ms());
      spdlog::info("job {}: answered from the cache of job {}", id,
                   cached->job.id());
    }
  }
  r.stored_bytes = TreeBytes(paths.dir);
  MG_RETURN_IF_ERROR(d_.scheduler->Accept(&r));
  cleanup.dir.clear();
  spdlog::info("job {}: accepted for tenant {} ({} images, {} bytes, {})", id,
               tenant, upload.num_images(), upload.received_bytes(),
               MethodName(job.options().method()));
  *reply = job;
  d_.scheduler->Decorate(reply);
  return OkStatus();
}

grpc::Status MaterialGanService::WatchJob(
    grpc::ServerContext* ctx, const pb::WatchJobRequest* request,
    grpc::ServerWriter<pb::JobEvent>* writer) {
  return Handle("WatchJob", ctx, [&](const std::string& tenant) -> Status {
    MG_ASSIGN_OR_RETURN(JobRecord r, OwnedJob(tenant, request->id()));
    return Watch(ctx, r, writer);
  });
}

Status MaterialGanService::Watch(grpc::ServerContext* ctx,
                                 const JobRecord& record,
                                 grpc::ServerWriter<pb::JobEvent>* writer) {
  std::shared_ptr<Subscription> sub = d_.hub->Subscribe(record.job.id());
  if (!sub) {
    // No history in memory (finished before this server started): the
    // stored outcome is the whole story.
    pb::JobEvent e;
    e.set_seq(1);
    e.set_job_id(record.job.id());
    e.set_unix_ms(record.job.finished_unix_ms());
    e.set_kind(pb::STATE);
    e.set_state(record.job.state());
    e.set_message(record.job.error());
    if (record.job.state() == pb::SUCCEEDED) {
      pb::JobEvent summary = e;
      summary.set_kind(pb::SUMMARY);
      summary.set_summary_json(record.job.summary_json());
      writer->Write(summary);
      e.set_seq(2);
    }
    writer->Write(e);
    return OkStatus();
  }
  pb::JobEvent event;
  while (true) {
    switch (sub->Next(&event, std::chrono::milliseconds(250))) {
      case Subscription::Result::kEvent:
        if (!writer->Write(event)) {
          return CancelledError("watcher went away");
        }
        break;
      case Subscription::Result::kTimeout:
        if (ctx->IsCancelled()) return CancelledError("watcher went away");
        break;
      case Subscription::Result::kEnd:
        if (sub->dropped() > 0) {
          spdlog::info("job {}: a slow watcher skipped {} progress events",
                       record.job.id(), sub->dropped());
        }
        return OkStatus();
    }
  }
}

grpc::Status MaterialGanService::GetJob(grpc::ServerContext* ctx,
                                        const pb::GetJobRequest* request,
                                        pb::Job* reply) {
  return Handle("GetJob", ctx, [&](const std::string& tenant) -> Status {
    MG_ASSIGN_OR_RETURN(JobRecord r, OwnedJob(tenant, request->id()));
    *reply = r.job;
    d_.scheduler->Decorate(reply);
    return OkStatus();
  });
}

grpc::Status MaterialGanService::ListJobs(grpc::ServerContext* ctx,
                                          const pb::ListJobsRequest* request,
                                          pb::ListJobsResponse* reply) {
  return Handle("ListJobs", ctx, [&](const std::string& tenant) -> Status {
    int size = request->page_size();
    if (size < 0) return InvalidArgumentError("page_size must be >= 0");
    if (size == 0) size = kDefaultPageSize;
    size = std::min(size, kMaxPageSize);
    JobQuery q;
    q.tenant = tenant;
    if (request->state_filter() != pb::JOB_STATE_UNSPECIFIED) {
      q.states = {request->state_filter()};
    }
    if (!request->page_token().empty()) {
      try {
        q.before_seq = std::stoll(request->page_token());
      } catch (const std::exception&) {
        return InvalidArgumentError("page_token is not one this server gave");
      }
    }
    q.limit = size + 1;
    MG_ASSIGN_OR_RETURN(std::vector<JobRecord> rows, d_.store->List(q));
    for (int i = 0; i < static_cast<int>(rows.size()) && i < size; ++i) {
      pb::Job* job = reply->add_jobs();
      *job = rows[i].job;
      d_.scheduler->Decorate(job);
    }
    if (static_cast<int>(rows.size()) > size) {
      reply->set_next_page_token(std::to_string(rows[size - 1].seq));
    }
    return OkStatus();
  });
}

grpc::Status MaterialGanService::CancelJob(grpc::ServerContext* ctx,
                                           const pb::CancelJobRequest* request,
                                           pb::Job* reply) {
  return Handle("CancelJob", ctx, [&](const std::string& tenant) -> Status {
    MG_RETURN_IF_ERROR(OwnedJob(tenant, request->id()).status());
    MG_ASSIGN_OR_RETURN(JobRecord r, d_.scheduler->Cancel(request->id()));
    *reply = r.job;
    d_.scheduler->Decorate(reply);
    return OkStatus();
  });
}

grpc::Status MaterialGanService::DownloadResults(
    grpc::ServerContext* ctx, const pb::DownloadResultsRequest* request,
    grpc::ServerWriter<pb::FileChunk>* writer) {
  return Handle(
      "DownloadResults", ctx, [&](const std::string& tenant) -> Status {
        MG_ASSIGN_OR_RETURN(JobRecord r, OwnedJob(tenant, request->id()));
        return Download(ctx, r, request->final_only(), writer);
      });
}

Status MaterialGanService::Download(grpc::ServerContext* ctx,
                                    const JobRecord& record, bool final_only,
                                    grpc::ServerWriter<pb::FileChunk>* writer) {
  if (record.job.state() != pb::SUCCEEDED) {
    return FailedPreconditionError("job " + record.job.id() + " is " +
                                   StateName(record.job.state()) +
                                   "; results exist once it has SUCCEEDED");
  }
  const std::string root =
      PathsFor(d_.config->data_dir, record.job.id()).output;
  std::vector<fs::path> files;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(root, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    if (final_only && it.depth() > 0) continue;
    files.push_back(it->path());
  }
  if (ec || files.empty()) {
    return DataLossError("results of job " + record.job.id() +
                         " are missing on the server");
  }
  std::sort(files.begin(), files.end());
  std::string buffer(kDownloadChunk, '\0');
  for (const fs::path& path : files) {
    std::ifstream in(path, std::ios::binary);
    const int64_t size = static_cast<int64_t>(fs::file_size(path, ec));
    const std::string rel = fs::relative(path, root).generic_string();
    int64_t offset = 0;
    do {
      in.read(buffer.data(), buffer.size());
      std::streamsize n = in.gcount();
      pb::FileChunk chunk;
      chunk.set_name(rel);
      chunk.set_size(size);
      chunk.set_offset(offset);
      chunk.set_data(buffer.data(), static_cast<size_t>(n));
      offset += n;
      chunk.set_last(offset >= size || n == 0);
      if (ctx->IsCancelled() || !writer->Write(chunk)) {
        return CancelledError("download cancelled by client");
      }
      if (n == 0) break;
    } while (offset < size);
  }
  return OkStatus();
}

grpc::Status MaterialGanService::DeleteJob(grpc::ServerContext* ctx,
                                           const pb::DeleteJobRequest* request,
                                           pb::DeleteJobResponse*) {
  return Handle("DeleteJob", ctx, [&](const std::string& tenant) -> Status {
    MG_RETURN_IF_ERROR(OwnedJob(tenant, request->id()).status());
    return d_.scheduler->Delete(request->id());
  });
}

grpc::Status MaterialGanService::DeleteTenantData(
    grpc::ServerContext* ctx, const pb::DeleteTenantDataRequest*,
    pb::DeleteTenantDataResponse* reply) {
  return Handle(
      "DeleteTenantData", ctx, [&](const std::string& tenant) -> Status {
        JobQuery q;
        q.tenant = tenant;
        MG_ASSIGN_OR_RETURN(std::vector<JobRecord> rows, d_.store->List(q));
        for (const JobRecord& r : rows) {
          MG_RETURN_IF_ERROR(d_.scheduler->Delete(r.job.id()));
        }
        reply->set_jobs_deleted(static_cast<int>(rows.size()));
        spdlog::info("tenant {}: deleted {} job(s)", tenant, rows.size());
        return OkStatus();
      });
}

}  // namespace mg::server
