// Honest ETAs: on the bundled sample, the first ETA of a job and the ETA at
// every stage change are within 30 % of the time the job really had left,
// once the server has run the configuration before (it learns the stage
// profile from its own runs: server/jobs/eta.h). Per-pixel and a small
// MaterialGAN model.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

// Relative tolerance of the issue, and an absolute floor for the last
// sub-second stages, where event timestamps (ms) and scheduling jitter are
// a large share of what is left.
constexpr double kRelative = 0.30, kFloorSeconds = 0.5;

struct EtaSample {
  std::string what;
  double eta = 0, actual = 0;
};

// Watches `id` to its end; one sample for the acceptance, the start of the
// run and every change of stage.
std::vector<EtaSample> RecordEtas(pb::MaterialGan::Stub* stub,
                                  const pb::Job& accepted) {
  auto ctx = Context();
  pb::WatchJobRequest request;
  request.set_id(accepted.id());
  auto reader = stub->WatchJob(ctx.get(), request);
  std::vector<pb::JobEvent> events;
  pb::JobEvent e;
  while (reader->Read(&e)) events.push_back(e);
  EXPECT_TRUE(reader->Finish().ok());
  EXPECT_FALSE(events.empty());
  if (events.empty()) return {};
  EXPECT_EQ(events.back().state(), pb::SUCCEEDED);
  const int64_t end_ms = events.back().unix_ms();
  std::vector<EtaSample> samples;
  samples.push_back({"at submission", accepted.eta_seconds(),
                     (end_ms - accepted.created_unix_ms()) / 1000.0});
  std::string stage;
  for (const pb::JobEvent& ev : events) {
    const bool started = ev.kind() == pb::STATE && ev.state() == pb::RUNNING;
    const bool changed =
        (ev.kind() == pb::PROGRESS || ev.kind() == pb::WARNING) &&
        ev.stage() != stage;
    if (ev.kind() == pb::PROGRESS || ev.kind() == pb::WARNING)
      stage = ev.stage();
    if (!started && !changed) continue;
    samples.push_back({started ? "run start" : "stage " + ev.stage(),
                       ev.eta_seconds(), (end_ms - ev.unix_ms()) / 1000.0});
  }
  return samples;
}

std::string Report(const std::vector<EtaSample>& samples) {
  std::ostringstream o;
  for (const EtaSample& s : samples)
    o << "  " << s.what << ": eta " << s.eta << " s, actual " << s.actual
      << " s\n";
  return o.str();
}

// Runs one warm-up job of `options` (the server learns its profile), then
// an identical one with another seed, and checks the second's ETAs.
void ExpectHonestEtas(ServerProcess& server, pb::JobOptions options) {
  auto stub = server.Stub();
  const auto files =
      ReadFolder(std::string(MG_SOURCE_DIR) + "/samples/cards-blue");
  pb::SubmitHeader header;
  *header.mutable_options() = options;
  header.mutable_options()->set_seed(1);
  pb::Job warm;
  ASSERT_TRUE(SubmitFiles(stub.get(), header, files, &warm).ok());
  pb::Job done;
  ASSERT_TRUE(WaitForState(stub.get(), warm.id(), pb::SUCCEEDED, 240, &done))
      << done.error() << " (server log " << server.log_path() << ")";

  header.mutable_options()->set_seed(2);  // not answered from the cache
  pb::Job measured;
  ASSERT_TRUE(SubmitFiles(stub.get(), header, files, &measured).ok());
  const std::vector<EtaSample> samples = RecordEtas(stub.get(), measured);
  ASSERT_GE(samples.size(), 4u) << Report(samples);
  for (const EtaSample& s : samples) {
    EXPECT_LE(std::abs(s.eta - s.actual),
              std::max(kRelative * s.actual, kFloorSeconds))
        << s.what << "\n"
        << Report(samples);
  }
}

TEST(EtaAccuracy, PerPixelOnTheBundledSample) {
  const std::string root = MakeTempDir("mg-eta-pp-");
  ServerProcess server(root + "/data");
  ASSERT_TRUE(server.Start()) << "see " << server.log_path();
  ExpectHonestEtas(server, PerPixel(120, 0));
  fs::remove_all(root);
}

TEST(EtaAccuracy, SmallMaterialGanOnTheBundledSample) {
  const std::string root = MakeTempDir("mg-eta-gan-");
  ASSERT_TRUE(MakeTinyModel(root + "/model", 3))
      << "see " << root << "/model.log";
  ServerProcess server(root + "/data", {"--model", root + "/model"});
  ASSERT_TRUE(server.Start()) << "see " << server.log_path();
  pb::JobOptions options;
  options.set_method(pb::MATERIALGAN);
  options.set_iterations(40);
  ExpectHonestEtas(server, options);
  fs::remove_all(root);
}

}  // namespace
}  // namespace mg::testing
