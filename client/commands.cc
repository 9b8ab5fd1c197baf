#include "client/commands.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>

#include "client/backoff.h"
#include "client/error_output.h"
#include "client/exit_codes.h"
#include "client/idempotency_key.h"
#include "client/job_format.h"
#include "client/output.h"
#include "client/resuming_watch.h"
#include "client/transfer_progress.h"
#include "client/upload.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "materialgan/v1/materialgan.grpc.pb.h"

namespace mg::client {

namespace fs = std::filesystem;

namespace {

const std::set<std::string> kCalibration = {
    "camera_pos.txt", "light_pos.txt", "image_size.txt", "light_power.txt"};

bool IsImage(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

// A local error: printed like a refused call's, without a reason.
int FailLocally(int exit_code, const std::string& message, bool json) {
  PrintError(
      "",
      LocalError(exit_code == kExitUsage ? grpc::StatusCode::INVALID_ARGUMENT
                                         : grpc::StatusCode::UNKNOWN,
                 message),
      json);
  return exit_code;
}

// The files to upload: a folder's photos and calibration files, or the
// listed files themselves.
bool CollectFiles(const std::vector<std::string>& inputs,
                  std::vector<fs::path>* files, bool json) {
  std::error_code ec;
  if (inputs.size() == 1 && fs::is_directory(inputs[0], ec)) {
    for (const auto& entry : fs::directory_iterator(inputs[0], ec)) {
      const fs::path& p = entry.path();
      // report.json: mgregister's report, for the photos it dropped.
      if (entry.is_regular_file() &&
          (IsImage(p) || kCalibration.count(p.filename().string()) ||
           p.filename() == "report.json")) {
        files->push_back(p);
      }
    }
  } else {
    for (const std::string& in : inputs) {
      if (!fs::is_regular_file(in, ec)) {
        FailLocally(kExitUsage, in + " is not a file or folder", json);
        return false;
      }
      files->push_back(in);
    }
  }
  std::sort(files->begin(), files->end());
  return true;
}

// Streams events until the job ends; the exit code follows its final state.
int StreamEvents(const Connection& c, const std::string& id, bool json,
                 bool quiet) {
  EventPrinter printer(json, quiet);
  pb::JobState last = pb::JOB_STATE_UNSPECIFIED;
  grpc::Status s = WatchResuming(c, id, [&](const pb::JobEvent& event) {
    printer.Print(event);
    if (event.kind() == pb::STATE) last = event.state();
  });
  printer.Finish();
  if (!s.ok()) return FailedCall(s, "watch " + id, json);
  switch (last) {
    case pb::SUCCEEDED:
      return kExitOk;
    case pb::FAILED:
      return kExitJobFailed;
    case pb::CANCELLED:
      return kExitJobCancelled;
    default:
      return FailLocally(kExitError,
                         "watch of " + id + " ended before the job did", json);
  }
}

}  // namespace

int Submit(const Connection& c, const SubmitArgs& args, bool json) {
  std::vector<fs::path> files;
  if (!CollectFiles(args.inputs, &files, json)) return kExitUsage;
  pb::SubmitHeader header;
  *header.mutable_options() = args.options;
  header.set_label(args.label);
  // A key of its own when the user gave none: a retried submit (below, or
  // by the user after a lost reply) then returns the first job.
  header.set_idempotency_key(args.idempotency_key.empty()
                                 ? NewIdempotencyKey()
                                 : args.idempotency_key);
  bool has_calibration = false;
  for (const fs::path& f : files) {
    std::error_code ec;
    pb::FileInfo* info = header.add_files();
    info->set_name(f.filename().string());
    info->set_size(static_cast<int64_t>(fs::file_size(f, ec)));
    if (ec) return FailLocally(kExitUsage, "cannot read " + f.string(), json);
    has_calibration |= kCalibration.count(f.filename().string()) > 0;
  }
  if (args.frame_size_cm > 0) {
    header.mutable_raw_photos()->set_frame_size_cm(args.frame_size_cm);
    header.mutable_raw_photos()->set_frame_depth_cm(args.frame_depth_cm);
  } else if (!has_calibration && !files.empty()) {
    return FailLocally(kExitUsage,
                       "no calibration files (camera_pos.txt, ...): for raw "
                       "photos of the tag frame pass --frame-size-cm",
                       json);
  }

  // A file that changed since it was measured is sent as it is now; the
  // server rejects the mismatch with the declared size.
  int64_t total_bytes = 0;
  for (const pb::FileInfo& f : header.files()) total_bytes += f.size();
  auto stub = pb::MaterialGan::NewStub(c.channel());
  pb::Job job;
  grpc::Status s;
  Backoff backoff;
  do {  // again from the first byte after UNAVAILABLE
    std::vector<std::ifstream> streams;
    std::vector<UploadFile> uploads;
    streams.reserve(files.size());  // uploads point into it
    for (const fs::path& f : files) {
      streams.emplace_back(f, std::ios::binary);
      if (!streams.back())
        return FailLocally(kExitUsage, "cannot read " + f.string(), json);
      uploads.push_back({f.filename().string(), &streams.back()});
    }
    c.WaitUntilConnected();
    auto ctx = c.Context(false);
    TransferProgress meter("uploading", total_bytes,
                           static_cast<int>(files.size()),
                           ShowProgress(args.quiet), std::cerr);
    s = Upload(
        stub.get(), ctx.get(), header, uploads, &job,
        [&meter](int64_t bytes, int done) { meter.Update(bytes, done); });
    meter.Finish();
  } while (!s.ok() && backoff.Retry(s));
  if (!s.ok()) return FailedCall(s, "submit", json);
  if (json) {
    std::cout << ToJsonLine(job) << std::endl;
  } else {
    std::cout << job.id() << std::endl;
    if (job.eta_seconds() > 0 && !args.watch) {
      std::cerr << "estimated time: " << FormatDuration(job.eta_seconds())
                << "\n";
    }
  }
  if (!args.watch) return kExitOk;
  return StreamEvents(c, job.id(), json, args.quiet);
}

int Watch(const Connection& c, const std::string& id, bool json, bool quiet) {
  return StreamEvents(c, id, json, quiet);
}

int Get(const Connection& c, const std::string& id, bool json) {
  auto stub = pb::MaterialGan::NewStub(c.channel());
  auto ctx = c.Context(true);
  pb::GetJobRequest request;
  request.set_id(id);
  pb::Job job;
  grpc::Status s = stub->GetJob(ctx.get(), request, &job);
  if (!s.ok()) return FailedCall(s, "get " + id, json);
  std::cout << (json ? ToJsonLine(job) + "\n" : DescribeJob(job, NowUnixMs()));
  return kExitOk;
}

int List(const Connection& c, const ListArgs& args, bool json) {
  pb::ListJobsRequest request;
  const int limit = args.limit;
  request.set_label_filter(args.label);
  if (!args.state.empty()) {
    pb::JobState filter;
    std::string upper = args.state;
    std::transform(upper.begin(), upper.end(), upper.begin(), ::toupper);
    if (!pb::JobState_Parse(upper, &filter)) {
      return FailLocally(kExitUsage, "unknown state " + args.state, json);
    }
    request.set_state_filter(filter);
  }
  // The table shows no summaries: leave them out of the replies.
  if (!json) request.set_view(pb::JOB_VIEW_BASIC);
  auto stub = pb::MaterialGan::NewStub(c.channel());
  int printed = 0;
  std::vector<pb::Job> table;  // human output: aligned once all are in
  do {
    request.set_page_size(limit > 0 ? std::min(limit - printed, 500) : 200);
    auto ctx = c.Context(true);
    pb::ListJobsResponse reply;
    grpc::Status s = stub->ListJobs(ctx.get(), request, &reply);
    if (!s.ok()) return FailedCall(s, "list", json);
    for (const pb::Job& job : reply.jobs()) {
      if (json) {
        std::cout << ToJsonLine(job) << "\n";
      } else {
        table.push_back(job);
      }
      ++printed;
    }
    request.set_page_token(reply.next_page_token());
  } while (!request.page_token().empty() && (limit <= 0 || printed < limit));
  if (!json) {
    if (table.empty()) {
      std::cerr << "no jobs\n";
    } else {
      std::cout << FormatJobTable(table, NowUnixMs());
    }
  }
  return kExitOk;
}

int Cancel(const Connection& c, const std::string& id, bool json) {
  auto stub = pb::MaterialGan::NewStub(c.channel());
  auto ctx = c.Context(true);
  pb::CancelJobRequest request;
  request.set_id(id);
  pb::Job job;
  grpc::Status s = stub->CancelJob(ctx.get(), request, &job);
  if (!s.ok()) return FailedCall(s, "cancel " + id, json);
  if (json) {
    std::cout << ToJsonLine(job) << "\n";
  } else {
    std::cout << id << " " << pb::JobState_Name(job.state())
              << (job.state() == pb::RUNNING ? " (stops at its next step)" : "")
              << "\n";
  }
  return kExitOk;
}

int Download(const Connection& c, const std::string& id, const std::string& dir,
             bool final_only, bool json, bool quiet) {
  auto stub = pb::MaterialGan::NewStub(c.channel());
  auto ctx = c.Context(false);
  pb::DownloadResultsRequest request;
  request.set_id(id);
  request.set_final_only(final_only);
  auto reader = stub->DownloadResults(ctx.get(), request);
  pb::FileChunk chunk;
  std::ofstream out;
  std::string current;
  int files = 0;
  int64_t bytes = 0;
  TransferProgress meter("downloading", 0, 0, ShowProgress(quiet), std::cerr);
  while (reader->Read(&chunk)) {
    fs::path rel(chunk.name());
    bool safe = !rel.empty() && rel.is_relative();
    for (const auto& part : rel) safe &= part != "..";
    if (!safe) {
      ctx->TryCancel();
      reader->Finish();
      return FailLocally(kExitError, "refusing unsafe path " + chunk.name(),
                         json);
    }
    if (chunk.name() != current) {
      out.close();
      fs::path target = fs::path(dir) / rel;
      fs::create_directories(target.parent_path());
      out.open(target, std::ios::binary | std::ios::trunc);
      if (!out) {
        ctx->TryCancel();
        reader->Finish();
        return FailLocally(kExitError, "cannot write " + target.string(), json);
      }
      current = chunk.name();
      ++files;
    }
    out.write(chunk.data().data(),
              static_cast<std::streamsize>(chunk.data().size()));
    bytes += static_cast<int64_t>(chunk.data().size());
    meter.Update(bytes, files - (chunk.last() ? 0 : 1));
  }
  meter.Finish();
  out.close();
  grpc::Status s = reader->Finish();
  if (!s.ok()) return FailedCall(s, "download " + id, json);
  if (json) {
    std::cout << "{\"id\":\"" << id << "\",\"files\":" << files
              << ",\"bytes\":" << bytes << "}\n";
  } else {
    std::cerr << "wrote " << files << " files (" << bytes << " bytes) to "
              << dir << "\n";
  }
  return kExitOk;
}

int Delete(const Connection& c, const std::string& id, bool json) {
  auto stub = pb::MaterialGan::NewStub(c.channel());
  auto ctx = c.Context(true);
  pb::DeleteJobRequest request;
  request.set_id(id);
  pb::DeleteJobResponse reply;
  grpc::Status s = stub->DeleteJob(ctx.get(), request, &reply);
  if (!s.ok()) return FailedCall(s, "delete " + id, json);
  if (json) {
    std::cout << nlohmann::json({{"id", id}, {"deleted", true}})
                     .dump(-1, ' ', false,
                           nlohmann::json::error_handler_t::replace)
              << "\n";
  } else {
    std::cout << "deleted " << id << "\n";
  }
  return kExitOk;
}

int DeleteTenant(const Connection& c, bool json) {
  auto stub = pb::MaterialGan::NewStub(c.channel());
  auto ctx = c.Context(true);
  pb::DeleteTenantDataResponse reply;
  grpc::Status s =
      stub->DeleteTenantData(ctx.get(), pb::DeleteTenantDataRequest(), &reply);
  if (!s.ok()) return FailedCall(s, "delete-all", json);
  if (json) {
    std::cout << ToJsonLine(reply) << "\n";
  } else {
    std::cout << "deleted " << reply.jobs_deleted() << " job(s)\n";
  }
  return kExitOk;
}

int Health(const Connection& c, const std::string& service, bool json) {
  auto stub = grpc::health::v1::Health::NewStub(c.channel());
  auto ctx = c.Context(true);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse reply;
  grpc::Status s = stub->Check(ctx.get(), request, &reply);
  if (!s.ok()) return FailedCall(s, "health", json);
  if (json) {
    std::cout << ToJsonLine(reply) << "\n";
  } else {
    std::cout << grpc::health::v1::HealthCheckResponse::ServingStatus_Name(
                     reply.status())
              << "\n";
  }
  return reply.status() == grpc::health::v1::HealthCheckResponse::SERVING
             ? kExitOk
             : kExitError;
}

}  // namespace mg::client
