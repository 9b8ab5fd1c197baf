// A perpixel job end to end through the real mgclient: submit --watch
// --json, get --json, download; plus several concurrent submissions and a
// late watcher through the generated stubs.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <sstream>
#include <thread>
#include <opencv2/imgcodecs.hpp>

#include "core/engine/optim/pixel_maps.h"
#include "core/io/map_io.h"
#include "tests/service/harness.h"
#include "tests/service/job_results.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// 5 views of 32^2 at a 32^2 working size: a few engine steps take
// milliseconds, so each job finishes in well under a second.
constexpr int kViews = 5, kSize = 32, kIterations = 5;

class EndToEnd : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = MakeTempDir("mg-e2e-");
    capture_ = root_ + "/capture";
    WriteSyntheticCapture(capture_, kViews, kSize);
    server_ = new ServerProcess(root_ + "/data", {"--workers", "2"});
    ASSERT_TRUE(server_->Start()) << "see " << server_->log_path();
  }
  static void TearDownTestSuite() {
    delete server_;
    RemoveTree(root_);
  }
  static std::vector<std::string> Args(std::vector<std::string> rest) {
    std::vector<std::string> a = {"--server", server_->address()};
    a.insert(a.end(), rest.begin(), rest.end());
    return a;
  }
  static inline std::string root_, capture_;
  static inline ServerProcess* server_ = nullptr;
};

TEST_F(EndToEnd, ClientSubmitWatchGetDownload) {
  ClientResult r = RunClient(
      Args({"submit", capture_, "--method", "perpixel", "--iterations",
            std::to_string(kIterations), "--resolution", std::to_string(kSize),
            "--watch", "--json"}));
  ASSERT_EQ(r.exit_code, 0) << r.err << "\nserver log: " << server_->log_path();

  std::istringstream lines(r.out);
  std::string line;
  ASSERT_TRUE(std::getline(lines, line));
  json first = json::parse(line);
  const std::string id = first.at("id");
  EXPECT_EQ(first.at("state"), "QUEUED");
  std::vector<json> events;
  while (std::getline(lines, line)) events.push_back(json::parse(line));
  ASSERT_GE(events.size(), 3u);  // QUEUED, RUNNING, ..., SUCCEEDED
  // The first event is the acceptance and already carries an ETA.
  EXPECT_EQ(events.front().at("state"), "QUEUED");
  EXPECT_GT(events.front().at("eta_seconds").get<double>(), 0);
  EXPECT_EQ(events.back().at("kind"), "STATE");
  EXPECT_EQ(events.back().at("state"), "SUCCEEDED");
  // Exactly the requested steps, numbered 1..N: a request whose
  // --iterations got lost (adaptive stopping, a default count) fails here.
  std::vector<int> steps;
  for (const json& e : events) {
    // The engine's closing "done" event repeats the last step's number.
    if (e.at("kind") == "PROGRESS" && e.value("iteration", 0) > 0 &&
        e.value("stage", "") != "done") {
      EXPECT_EQ(e.value("stage", ""), "optimise") << e.dump();
      steps.push_back(e.at("iteration").get<int>());
      EXPECT_TRUE(e.at("losses").contains("total")) << e.dump();
    }
  }
  std::vector<int> expected(kIterations);
  std::iota(expected.begin(), expected.end(), 1);
  EXPECT_EQ(steps, expected);

  ClientResult got = RunClient(Args({"get", id, "--json"}));
  ASSERT_EQ(got.exit_code, 0) << got.err;
  EXPECT_EQ(json::parse(got.out).at("state"), "SUCCEEDED");

  const json summary =
      json::parse(json::parse(got.out).at("summary_json").get<std::string>());
  EXPECT_EQ(summary.at("iterations"), kIterations) << summary.dump();

  const std::string out = root_ + "/download";
  ClientResult dl = RunClient(Args({"download", id, out}));
  ASSERT_EQ(dl.exit_code, 0) << dl.err;
  // The maps: in range, fitted to the photos (better than the start), and
  // the PNGs are the same maps as the lossless copy.
  const torch::Tensor maps = ResultMaps(out);
  ASSERT_TRUE(maps.defined());
  ASSERT_EQ(maps.sizes().vec(), (std::vector<int64_t>{1, 9, kSize, kSize}));
  EXPECT_TRUE(torch::isfinite(maps).all().item<bool>());
  EXPECT_LE(maps.abs().max().item<double>(), 1.0);
  const double start =
      RenderRmse(PixelMaps::BroadConstInit(kSize, torch::kFloat32), capture_);
  EXPECT_LT(RenderRmse(maps, capture_), 0.9 * start);
  auto pngs = ReadMapPngs(out);
  ASSERT_TRUE(pngs.ok()) << pngs.status().ToString();
  EXPECT_LT((*pngs - maps).abs().max().item<double>(), 0.03);
}

TEST_F(EndToEnd, ConcurrentSubmissionsAllSucceed) {
  const int kJobs = 4;
  std::map<std::string, std::string> files = ReadFolder(capture_);
  std::vector<std::string> ids(kJobs);
  std::vector<std::thread> threads;
  for (int i = 0; i < kJobs; ++i) {
    threads.emplace_back([&, i] {
      auto stub = server_->Stub();
      pb::SubmitHeader header;
      // Distinct seeds keep the result cache out of this test.
      *header.mutable_options() = PerPixel(kIterations, kSize);
      header.mutable_options()->set_seed(100 + i);
      pb::Job job;
      grpc::Status s = SubmitFiles(stub.get(), header, files, &job);
      EXPECT_TRUE(s.ok()) << s.error_message();
      ids[i] = job.id();
    });
  }
  for (auto& t : threads) t.join();
  std::set<std::string> unique(ids.begin(), ids.end());
  EXPECT_EQ(unique.size(), static_cast<size_t>(kJobs));
  auto stub = server_->Stub();
  for (const std::string& id : ids) {
    pb::Job job;
    EXPECT_TRUE(WaitForState(stub.get(), id, pb::SUCCEEDED, 60, &job))
        << id << " is " << pb::JobState_Name(job.state()) << " " << job.error();
  }
}

TEST_F(EndToEnd, LateWatcherGetsHistoryThenEnd) {
  auto stub = server_->Stub();
  pb::JobOptions options = PerPixel(kIterations, kSize);
  options.set_seed(7);
  pb::Job job;
  ASSERT_TRUE(SubmitCapture(stub.get(), capture_, options, &job).ok());
  ASSERT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60));

  // Two watchers joining after the end both see the whole history, in order.
  for (int watcher = 0; watcher < 2; ++watcher) {
    grpc::Status status;
    const std::vector<pb::JobEvent> events =
        WatchAll(stub.get(), job.id(), &status);
    ASSERT_TRUE(status.ok());
    ASSERT_GE(events.size(), 3u);
    // A finished job's history is its archive (server/events/
    // event_archive.h): every event but the steps, with their own numbers.
    EXPECT_EQ(events.front().seq(), 1);
    for (size_t i = 1; i < events.size(); ++i) {
      EXPECT_GT(events[i].seq(), events[i - 1].seq());
      EXPECT_NE(events[i].kind(), pb::PROGRESS) << events[i].stage();
    }
    EXPECT_EQ(events.front().state(), pb::QUEUED);
    EXPECT_GT(events.front().eta_seconds(), 0);
    EXPECT_EQ(events.back().state(), pb::SUCCEEDED);
    EXPECT_EQ(events[events.size() - 2].kind(), pb::SUMMARY);
  }
}

TEST_F(EndToEnd, IdenticalSubmissionIsAnsweredFromCache) {
  auto stub = server_->Stub();
  pb::SubmitHeader header;
  *header.mutable_options() = PerPixel(kIterations, kSize);
  header.mutable_options()->set_seed(4242);
  auto files = ReadFolder(capture_);
  pb::Job first, second;
  ASSERT_TRUE(SubmitFiles(stub.get(), header, files, &first).ok());
  ASSERT_TRUE(WaitForState(stub.get(), first.id(), pb::SUCCEEDED, 60));
  ASSERT_TRUE(SubmitFiles(stub.get(), header, files, &second).ok());
  EXPECT_NE(second.id(), first.id());
  EXPECT_EQ(second.state(), pb::SUCCEEDED);
  EXPECT_TRUE(second.from_cache());
  // The cached answer is the first job's result, file for file.
  std::map<std::string, std::string> a, b;
  ASSERT_TRUE(DownloadAll(stub.get(), first.id(), &a).ok());
  ASSERT_TRUE(DownloadAll(stub.get(), second.id(), &b).ok());
  ASSERT_TRUE(a.count("maps.f32")) << "no maps.f32 among the results";
  for (const auto& [name, bytes] : a) {
    ASSERT_TRUE(b.count(name)) << name << " missing from the cached result";
    EXPECT_EQ(b.at(name), bytes) << name;
  }
  EXPECT_EQ(a.size(), b.size());
  // A different seed is a different job: not answered from the cache.
  header.mutable_options()->set_seed(4243);
  pb::Job third;
  ASSERT_TRUE(SubmitFiles(stub.get(), header, files, &third).ok());
  EXPECT_FALSE(third.from_cache());
}

// The cache answers only a submission whose photos are byte for byte the
// same as a finished job's, with the same options: one pixel of one photo
// changed, or two photos' contents swapped between their names, is a new
// capture and runs.
TEST_F(EndToEnd, CacheHitsOnlyForByteIdenticalPhotos) {
  auto stub = server_->Stub();
  pb::SubmitHeader header;
  *header.mutable_options() = PerPixel(kIterations, kSize);
  header.mutable_options()->set_seed(5151);
  const std::map<std::string, std::string> files = ReadFolder(capture_);
  pb::Job first;
  ASSERT_TRUE(SubmitFiles(stub.get(), header, files, &first).ok());
  ASSERT_TRUE(WaitForState(stub.get(), first.id(), pb::SUCCEEDED, 60));

  std::map<std::string, std::string> one_pixel = files;
  const std::string photo = "00.png";
  ASSERT_TRUE(one_pixel.count(photo)) << "the synthetic capture has no " << photo;
  const std::string& png = one_pixel.at(photo);
  cv::Mat image = cv::imdecode(
      std::vector<uchar>(png.begin(), png.end()), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(image.empty());
  image.at<cv::Vec3b>(0, 0)[0] ^= 1;
  std::vector<uchar> encoded;
  ASSERT_TRUE(cv::imencode(".png", image, encoded));
  one_pixel[photo] = std::string(encoded.begin(), encoded.end());

  std::map<std::string, std::string> swapped = files;
  std::swap(swapped.at("00.png"), swapped.at("01.png"));

  for (const auto* changed : {&one_pixel, &swapped}) {
    pb::Job job;
    ASSERT_TRUE(SubmitFiles(stub.get(), header, *changed, &job).ok());
    EXPECT_FALSE(job.from_cache())
        << (changed == &one_pixel ? "one pixel changed" : "photos swapped");
    EXPECT_TRUE(WaitForState(stub.get(), job.id(), pb::SUCCEEDED, 60));
  }
  // The unchanged photos still are.
  pb::Job again;
  ASSERT_TRUE(SubmitFiles(stub.get(), header, files, &again).ok());
  EXPECT_TRUE(again.from_cache());
}

TEST_F(EndToEnd, HealthCommand) {
  EXPECT_EQ(RunClient(Args({"health"})).exit_code, 0);
  // Nothing listens on a fresh port: exit code 3 (unavailable).
  ClientResult down =
      RunClient({"--server", "127.0.0.1:" + std::to_string(FreePort()),
                 "--timeout", "2", "health"});
  EXPECT_EQ(down.exit_code, 3) << down.err;
}

}  // namespace
}  // namespace mg::testing
