#include "server/api/service_impl.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>

#include "core/engine/catch_all.h"
#include "core/io/capture_io.h"
#include "core/io/image_io.h"
#include "core/io/registration/photo_io.h"
#include "core/io/registration/report_json.h"
#include "server/api/grpc_status.h"
#include "server/api/request_hash.h"
#include "server/api/server_info.h"
#include "server/api/store_watch.h"
#include "server/jobs/cache_key.h"
#include "server/jobs/job_id.h"
#include "server/jobs/job_options.h"
#include "server/metrics/upload_in_flight.h"
#include "server/upload/image_header.h"
#include "server/upload/upload_receiver.h"
#include "server/util/client_names.h"
#include "server/util/clock.h"
#include "server/util/error_reason.h"
#include "server/util/files.h"
#include "server/util/job_paths.h"
#include "server/util/logging.h"

namespace mg::server {

namespace fs = std::filesystem;

namespace {

constexpr size_t kDownloadChunk = 1 << 20;
constexpr int kDefaultPageSize = 50, kMaxPageSize = 500;
// Room in a ListJobs reply beyond its jobs (the page token, framing), and
// a repeated field's tag and length prefix per job.
constexpr size_t kReplyHeadroomBytes = 64 << 10, kRepeatedFieldBytes = 16;

// The stored outcome as the whole story, numbered after what the watcher
// has seen so that a resuming watcher still gets it.
void WriteStoredOutcome(const JobRecord& record, int64_t after_seq,
                        grpc::ServerWriter<pb::JobEvent>* writer) {
  pb::JobEvent e;
  e.set_seq(after_seq + 1);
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
    e.set_seq(after_seq + 2);
  }
  writer->Write(e);
}

}  // namespace

template <typename Body>
grpc::Status MaterialGanService::Handle(const char* method,
                                        grpc::ServerContext* ctx, Body&& body) {
  LogFields fields;
  fields.rpc = method;
  std::optional<ScopedLogFields> log_scope(std::in_place, fields);
  Status s;
  StatusOr<std::string> tenant = d_.auth->Authenticate(*ctx);
  if (!tenant.ok()) {
    s = tenant.status();
  } else {
    fields.tenant = *tenant;
    log_scope.reset();
    log_scope.emplace(fields);
    // The handler's wall: what the body throws becomes INTERNAL (or
    // RESOURCE_EXHAUSTED) with its message, never a dead process.
    s = CatchAll(method, [&]() -> Status { return body(*tenant); });
  }
  const std::string code = StatusCodeName(s.code());
  d_.metrics->ObserveRpc(method, code);
  if (!s.ok() && s.code() != StatusCode::kCancelled) {
    fields.code = code;
    ScopedLogFields code_scope(fields);
    LogRefusal(s);
  }
  return ToGrpc(s);
}

void MaterialGanService::LogRefusal(const Status& s) {
  const char* reason = InfoOf(DetailOf(s).reason).name;
  if (s.code() != StatusCode::kUnauthenticated) {
    spdlog::info("{} ({})", HumanMessage(s), reason);
    return;
  }
  d_.metrics->auth_failures().Increment();
  int64_t skipped = 0;
  if (!auth_log_.Take(LogBudget::Clock::now(), &skipped)) return;
  if (skipped == 0) {
    spdlog::info("{} ({})", HumanMessage(s), reason);
  } else {
    spdlog::info(
        "{} ({}; {} more since the last such line, not logged: see "
        "mg_auth_failures_total)",
        HumanMessage(s), reason, skipped);
  }
}

StatusOr<JobRecord> MaterialGanService::OwnedJob(const std::string& tenant,
                                                 const std::string& id) {
  // Before any look-up: a malformed id never reaches the store or a log
  // line in full.
  MG_RETURN_IF_ERROR(CheckJobId(id));
  MG_ASSIGN_OR_RETURN(JobRecord r, d_.store->Get(id));
  // The same answer as for an id that does not exist: other tenants' job
  // ids are not revealed.
  if (r.tenant != tenant) {
    return Refusal(Reason::kNotFound, "job " + id + " not found",
                   {{"job_id", id}});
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

Status MaterialGanService::CheckUploadedFiles(const pb::SubmitHeader& header,
                                              const std::string& dir) {
  if (!header.has_raw_photos()) {
    // The checks LoadCapture, then the job's report.json reader, make when
    // the job runs.
    MG_ASSIGN_OR_RETURN(CaptureFacts facts, CheckCaptureFolder(dir));
    return ReadCaptureRegistrationReport(dir, facts.views).status();
  }
  // Registration reads every photo with ReadPhoto: one at a time here.
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (HasImageExtension(entry.path().filename().string())) {
      MG_RETURN_IF_ERROR(ReadPhoto(entry.path().string()).status());
    }
  }
  return OkStatus();
}

Status MaterialGanService::Submit(
    grpc::ServerContext* ctx, grpc::ServerReader<pb::SubmitJobRequest>* reader,
    const std::string& tenant, pb::Job* reply) {
  // The stream holds an upload slot from its start, and the idle clock
  // runs from then on, the header's wait too.
  MG_ASSIGN_OR_RETURN(std::unique_ptr<UploadGate::Stream> stream,
                      uploads_.Open(tenant, [ctx] { ctx->TryCancel(); }));
  pb::SubmitJobRequest request;
  if (!reader->Read(&request) || !request.has_header()) {
    if (stream->timed_out()) return UploadIdleError();
    return InvalidArgumentError(
        "the first SubmitJob message must be the header");
  }
  stream->Touch(request.ByteSizeLong());
  const pb::SubmitHeader header = request.header();
  MG_RETURN_IF_ERROR(ValidateJobOptions(header.options()));
  if (NeedsModel(header.options()) && d_.model_fingerprint.empty()) {
    return Refusal(
        Reason::kModelMissing,
        "method materialgan needs a model and this server has none (start "
        "mgserver with --model); or submit with method perpixel",
        {{"field", "options.method"}});
  }
  const std::string id = NewJobId();
  const std::string staging =
      StagingDirFor(d_.config->data_dir, id,
                    d_.config->shared_store() ? d_.config->replica : "");
  UploadReceiver upload(header, staging, upload_limits());
  MG_RETURN_IF_ERROR(upload.CheckHeader());
  if (header.has_raw_photos()) {
    std::vector<std::string> photos;
    for (const pb::FileInfo& f : header.files()) photos.push_back(f.name());
    Status s = ValidateRegistrationOptions(
        photos, RegistrationOptionsFor(header.raw_photos()));
    if (!s.ok()) return FieldError("raw_photos", "raw_photos: " + s.message());
  }
  // Photos sent bound the views either way (registration may drop some;
  // the job checks again with the registered count).
  MG_RETURN_IF_ERROR(
      ValidateJobForCapture(header.options(), upload.num_images()));
  // Caps, and the memory without the photos (their size is not known yet),
  // before any byte is uploaded; the whole estimate once they are here.
  MG_RETURN_IF_ERROR(
      d_.scheduler->AdmitCost(header.options(), {upload.num_images(), 0}));

  // The key's job, if one holds it: a resubmission must be the same request.
  const std::string header_hash = HeaderHash(header);
  std::optional<JobRecord> holder;
  auto find_holder = [&]() -> Status {
    if (header.idempotency_key().empty()) return OkStatus();
    MG_ASSIGN_OR_RETURN(holder, d_.store->FindByIdempotencyKey(
                                    tenant, header.idempotency_key()));
    if (holder && !SameHeader(holder->request_hash, header_hash)) {
      return KeyTakenError(*holder);
    }
    return OkStatus();
  };
  MG_RETURN_IF_ERROR(find_holder());
  if (!holder) {
    Status room = d_.scheduler->CheckCapacity(tenant, upload.declared_bytes());
    // A racing request with the key may have committed meanwhile.
    if (!room.ok()) MG_RETURN_IF_ERROR(find_holder());
    if (!room.ok() && !holder) return room;
  }
  MG_RETURN_IF_ERROR(uploads_.Reserve(stream.get(), upload.declared_bytes()));

  // From here on the staging folder is removed on every error path.
  struct Cleanup {
    std::string dir;
    ~Cleanup() {
      if (!dir.empty()) RemoveTree(dir);
    }
  } cleanup{staging};
  MG_RETURN_IF_ERROR(upload.Open());
  UploadInFlight in_flight(d_.metrics);
  while (reader->Read(&request)) {
    if (!request.has_chunk()) {
      return InvalidArgumentError("only one header per SubmitJob stream");
    }
    stream->Touch(request.chunk().data().size());
    const double bytes = static_cast<double>(request.chunk().data().size());
    d_.metrics->upload_bytes().Increment(bytes);
    MG_RETURN_IF_ERROR(upload.Write(request.chunk()));
    in_flight.Staged(bytes);
  }
  stream->Received();
  if (stream->timed_out()) return UploadIdleError();
  if (ctx->IsCancelled()) return CancelledError("upload cancelled by client");
  MG_RETURN_IF_ERROR(upload.Finish());
  const std::string request_hash =
      RequestHash(header_hash, upload.ContentHash());
  // The same request again (a retry): its first job answers.
  auto answer_holder = [&](const JobRecord& h) -> Status {
    if (!h.request_hash.empty() && h.request_hash != request_hash) {
      return KeyTakenError(h);
    }
    *reply = h.job;
    d_.scheduler->Decorate(reply);
    return OkStatus();
  };
  if (holder) return answer_holder(*holder);
  // The whole estimate, the photos' decode priced from their headers,
  // before any pixel is decoded; then the decode waits for its share of
  // what submissions may decode at once.
  pb::Job uploaded;
  uploaded.set_num_images(upload.num_images());
  uploaded.set_raw_photos(header.has_raw_photos());
  const CaptureShape shape = CaptureShapeOf(uploaded, staging);
  const pb::JobOptions options = NormalizeJobOptions(header.options());
  MG_RETURN_IF_ERROR(d_.scheduler->AdmitCost(options, shape));
  {
    MG_ASSIGN_OR_RETURN(std::unique_ptr<DecodeGate::Hold> decoding,
                        decodes_.Acquire(shape.decode_bytes,
                                         [ctx] { return ctx->IsCancelled(); }));
    MG_RETURN_IF_ERROR(WithReason(
        WithClientNames(CheckUploadedFiles(header, staging), staging),
        Reason::kInvalidCapture));
  }

  JobRecord r;
  r.tenant = tenant;
  r.idempotency_key = header.idempotency_key();
  r.request_hash = request_hash;
  r.raw_photos = header.raw_photos();
  pb::Job& job = r.job;
  job.set_id(id);
  job.set_state(pb::QUEUED);
  *job.mutable_options() = options;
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
      LogJob(spdlog::level::info, id, "answered from the cache of job {}",
             cached->job.id());
    }
  }
  r.stored_bytes = TreeBytes(paths.dir);
  // The folder and its files are on disk before the record points at them.
  MG_RETURN_IF_ERROR(SyncTree(paths.dir));
  MG_RETURN_IF_ERROR(SyncPath(d_.config->data_dir + "/jobs"));
  MG_ASSIGN_OR_RETURN(bool committed, d_.scheduler->Accept(&r));
  if (!committed) return answer_holder(r);  // cleanup removes this upload
  cleanup.dir.clear();
  LogFields accepted;
  accepted.job_id = id;
  accepted.method = MethodName(job.options().method());
  ScopedLogFields accepted_scope(accepted);
  spdlog::info("accepted ({} images, {} bytes)", upload.num_images(),
               upload.received_bytes());
  *reply = job;
  d_.scheduler->Decorate(reply);
  return OkStatus();
}

grpc::Status MaterialGanService::WatchJob(
    grpc::ServerContext* ctx, const pb::WatchJobRequest* request,
    grpc::ServerWriter<pb::JobEvent>* writer) {
  return Handle("WatchJob", ctx, [&](const std::string& tenant) -> Status {
    MG_ASSIGN_OR_RETURN(JobRecord r, OwnedJob(tenant, request->id()));
    MG_ASSIGN_OR_RETURN(std::unique_ptr<WatcherGate::Ticket> place,
                        watchers_.Enter(tenant, r.job.id()));
    return Watch(ctx, r, request->after_seq(), writer);
  });
}

Status MaterialGanService::Watch(grpc::ServerContext* ctx,
                                 const JobRecord& record, int64_t after_seq,
                                 grpc::ServerWriter<pb::JobEvent>* writer) {
  if (after_seq < 0) return FieldError("after_seq", "after_seq must be >= 0");
  WatchHeartbeat heartbeat(record.job.id(), d_.config->watch_heartbeat_s,
                           after_seq);
  if (d_.config->shared_store()) {
    JobRecord latest;
    MG_ASSIGN_OR_RETURN(
        bool ended, StreamStoreEvents(d_.store, ctx, record.job.id(),
                                      &after_seq, writer, &heartbeat, &latest));
    if (!ended) WriteStoredOutcome(latest, after_seq, writer);
    return OkStatus();
  }
  std::shared_ptr<Subscription> sub = d_.hub->Subscribe(record.job.id());
  if (!sub) {
    // No history in memory (finished before this server started).
    WriteStoredOutcome(record, after_seq, writer);
    return OkStatus();
  }
  pb::JobEvent event;
  while (true) {
    switch (sub->Next(&event, std::chrono::milliseconds(250))) {
      case Subscription::Result::kEvent:
        // Seen before reconnecting; the terminal state always goes out, so
        // a watcher whose numbering came from a server process before a
        // restart (the hub numbers afresh) still learns how the job ended.
        if (event.seq() <= after_seq &&
            !(event.kind() == pb::STATE && IsTerminal(event.state()))) {
          break;
        }
        if (!writer->Write(event)) {
          return CancelledError("watcher went away");
        }
        heartbeat.Sent(event.seq());
        break;
      case Subscription::Result::kTimeout:
        if (ctx->IsCancelled() || !heartbeat.BeatIfQuiet(writer)) {
          return CancelledError("watcher went away");
        }
        break;
      case Subscription::Result::kEnd:
        if (sub->dropped() > 0) {
          LogJob(spdlog::level::info, record.job.id(),
                 "a slow watcher skipped {} progress events", sub->dropped());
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
    if (size < 0) return FieldError("page_size", "page_size must be >= 0");
    if (size == 0) size = kDefaultPageSize;
    size = std::min(size, kMaxPageSize);
    JobQuery q;
    q.tenant = tenant;
    if (request->state_filter() != pb::JOB_STATE_UNSPECIFIED) {
      q.states = {request->state_filter()};
    }
    if (!pb::JobView_IsValid(request->view())) {
      return FieldError(
          "view", "view: unknown value " + std::to_string(request->view()));
    }
    q.label = request->label_filter();
    q.updated_after_ms = request->updated_after_unix_ms();
    if (!request->page_token().empty()) {
      try {
        q.before_seq = std::stoll(request->page_token());
      } catch (const std::exception&) {
        return FieldError("page_token",
                          "page_token is not one this server gave");
      }
    }
    q.limit = size + 1;
    MG_ASSIGN_OR_RETURN(std::vector<JobRecord> rows, d_.store->List(q));
    // A page ends at `size` jobs or before the reply outgrows what the
    // server may send, whichever comes first; one job always fits (a
    // summary is bounded: server/jobs/result_summary.h).
    const size_t max_bytes =
        static_cast<size_t>(d_.config->max_send_message_bytes) -
        kReplyHeadroomBytes;
    size_t bytes = 0;
    int taken = 0;
    for (; taken < static_cast<int>(rows.size()) && taken < size; ++taken) {
      pb::Job job = rows[taken].job;
      if (request->view() == pb::JOB_VIEW_BASIC) job.clear_summary_json();
      d_.scheduler->Decorate(&job);
      const size_t job_bytes = job.ByteSizeLong() + kRepeatedFieldBytes;
      if (taken > 0 && bytes + job_bytes > max_bytes) break;
      bytes += job_bytes;
      *reply->add_jobs() = std::move(job);
    }
    if (taken < static_cast<int>(rows.size())) {
      reply->set_next_page_token(std::to_string(rows[taken - 1].seq));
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
    return Refusal(Reason::kJobNotSucceeded,
                   "job " + record.job.id() + " is " +
                       StateName(record.job.state()) +
                       "; results exist once it has SUCCEEDED",
                   {{"job_id", record.job.id()},
                    {"state", StateName(record.job.state())}});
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
    return Refusal(
        Reason::kResultsMissing,
        "results of job " + record.job.id() + " are missing on the server",
        {{"job_id", record.job.id()}});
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
        spdlog::info("deleted {} job(s) of the tenant", rows.size());
        return OkStatus();
      });
}

grpc::Status MaterialGanService::GetServerInfo(grpc::ServerContext* ctx,
                                               const pb::GetServerInfoRequest*,
                                               pb::ServerInfo* reply) {
  return Handle("GetServerInfo", ctx, [&](const std::string& tenant) -> Status {
    *reply = MakeServerInfo(*d_.config, upload_limits(), d_.model_files,
                            d_.model_fingerprint);
    return AddQuotas(*d_.config, d_.store, tenant, reply);
  });
}

UploadLimits MaterialGanService::upload_limits() const {
  return UploadLimits{d_.config->max_images, d_.config->max_upload_bytes,
                      d_.config->max_pixels, d_.config->max_label_bytes,
                      d_.config->max_idempotency_key_bytes};
}

UploadGate::Limits MaterialGanService::UploadGateLimits(const ServerConfig& c) {
  UploadGate::Limits limits;
  limits.max_uploads = c.max_uploads;
  limits.tenant_max_uploads = c.tenant_max_uploads;
  limits.max_staging_bytes = c.max_staging_bytes;
  limits.tenant_max_staging_bytes = c.tenant_max_staging_bytes;
  limits.idle_timeout_s = c.upload_idle_timeout_s;
  return limits;
}

Status MaterialGanService::UploadIdleError() const {
  const double timeout_s = d_.config->upload_idle_timeout_s;
  return Refusal(Reason::kDeadlineExceeded,
                 "the upload sent nothing for " + std::to_string(timeout_s) +
                     " s (--upload-idle-timeout) and was dropped",
                 {{"limit", "--upload-idle-timeout"},
                  {"limit_value", std::to_string(timeout_s)}});
}

Status MaterialGanService::KeyTakenError(const JobRecord& holder) {
  return Refusal(Reason::kAlreadyExists,
                 "idempotency_key '" + holder.idempotency_key +
                     "' already names job " + holder.job.id() +
                     ", submitted with other options, files or label; use a "
                     "new key for a new request",
                 {{"field", "idempotency_key"}, {"job_id", holder.job.id()}});
}

}  // namespace mg::server
