#include "tests/service/job_results.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/engine/flash_renderer.h"
#include "core/io/capture_io.h"
#include "core/io/map_io.h"

namespace mg::testing {

namespace fs = std::filesystem;

std::vector<pb::JobEvent> WatchAll(pb::MaterialGan::Stub* stub,
                                   const std::string& id, grpc::Status* status,
                                   const std::string& token) {
  auto ctx = Context(token);
  pb::WatchJobRequest req;
  req.set_id(id);
  auto reader = stub->WatchJob(ctx.get(), req);
  std::vector<pb::JobEvent> events;
  pb::JobEvent e;
  while (reader->Read(&e)) events.push_back(e);
  grpc::Status s = reader->Finish();
  if (status) *status = s;
  return events;
}

grpc::Status DownloadAll(pb::MaterialGan::Stub* stub, const std::string& id,
                         std::map<std::string, std::string>* files,
                         const std::string& token) {
  auto ctx = Context(token);
  pb::DownloadResultsRequest req;
  req.set_id(id);
  auto reader = stub->DownloadResults(ctx.get(), req);
  pb::FileChunk chunk;
  files->clear();
  while (reader->Read(&chunk)) {
    std::string& bytes = (*files)[chunk.name()];
    if (static_cast<int64_t>(bytes.size()) != chunk.offset()) {
      ADD_FAILURE() << chunk.name() << ": chunk at " << chunk.offset()
                    << " after " << bytes.size() << " bytes";
    }
    bytes += chunk.data();
  }
  return reader->Finish();
}

void WriteFiles(const std::string& dir,
                const std::map<std::string, std::string>& files) {
  for (const auto& [name, bytes] : files) {
    const fs::path path = fs::path(dir) / name;
    fs::create_directories(path.parent_path());
    std::ofstream(path, std::ios::binary) << bytes;
  }
}

std::vector<pb::JobEvent> StepEvents(const std::vector<pb::JobEvent>& events,
                                     const std::string& stage) {
  std::vector<pb::JobEvent> steps;
  for (const auto& e : events)
    if (e.kind() == pb::PROGRESS && e.stage() == stage && e.iteration() > 0)
      steps.push_back(e);
  return steps;
}

torch::Tensor ResultMaps(const std::string& result_dir) {
  auto maps = ReadMapsFloat(result_dir + "/maps.f32");
  EXPECT_TRUE(maps.ok()) << maps.status().ToString();
  return maps.ok() ? *maps : torch::Tensor();
}

double RenderRmse(const torch::Tensor& maps, const std::string& capture_dir) {
  auto capture = LoadCapture(capture_dir);
  EXPECT_TRUE(capture.ok()) << capture.status().ToString();
  if (!capture.ok()) return INFINITY;
  torch::NoGradGuard no_grad;
  const int64_t res = maps.size(-1);
  FlashRenderer renderer(capture->lighting, res);
  auto photos = ResampleImages(capture->images, res);
  auto renders = renderer.Render(maps.to(torch::kFloat32))[0];
  return std::sqrt((renders - photos).pow(2).mean().item<double>());
}

}  // namespace mg::testing
