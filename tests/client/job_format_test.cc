// mgclient's human output against golden text built from fixed job records
// (client/job_format.h), and the progress meter's terminal switch.
#include "client/job_format.h"

#include <gtest/gtest.h>

#include <sstream>

#include "client/transfer_progress.h"

namespace mg::client {
namespace {

// 2026-12-15 10:00:00 UTC.
constexpr int64_t kNow = 1797328800000;

const char* const kSummary = R"({
  "method": "perpixel", "start": "flat", "iterations": 300,
  "trial_iterations": 0, "seconds": 19.84,
  "losses": {"mse": 0.001234, "vgg": 0, "total": 0.001234},
  "nonfinite_events": 2, "views_fitted": 6, "heldout_views": 1,
  "heldout_rmse": 0.04125, "resolutions": [256, 256, 512],
  "files": ["dif.png", "nom.png", "rgh.png", "spe.png", "summary.json"],
  "warnings": ["photo 03.png dropped by registration: 2 tags seen"],
  "options": {"lr": 0.02, "vgg_layer_weights": [1, 2, 3]}
})";

pb::Job FinishedJob() {
  pb::Job job;
  job.set_id("j-0042");
  job.set_state(pb::SUCCEEDED);
  job.mutable_options()->set_method(pb::PERPIXEL);
  job.set_label("cards");
  job.set_num_images(7);
  job.set_created_unix_ms(kNow - 185000);  // 3 min 5 s ago
  job.set_started_unix_ms(kNow - 184000);
  job.set_finished_unix_ms(kNow - 184000 + 125500);  // ran 2 min 5.5 s
  job.set_attempts(1);
  job.set_summary_json(kSummary);
  return job;
}

TEST(FormatDuration, SecondsThenMinutesThenHours) {
  EXPECT_EQ(FormatDuration(0), "0.0 s");
  EXPECT_EQ(FormatDuration(19.84), "19.8 s");
  EXPECT_EQ(FormatDuration(125.5), "2m 6s");
  EXPECT_EQ(FormatDuration(3600 + 125), "1h 2m");
  EXPECT_EQ(FormatDuration(-1), "?");
}

TEST(FormatAgo, RelativeUnits) {
  EXPECT_EQ(FormatAgo(kNow - 2000, kNow), "just now");
  EXPECT_EQ(FormatAgo(kNow - 40000, kNow), "40 s ago");
  EXPECT_EQ(FormatAgo(kNow - 185000, kNow), "3 min ago");
  EXPECT_EQ(FormatAgo(kNow - 2 * 3600000 - 5, kNow), "2 h ago");
  EXPECT_EQ(FormatAgo(kNow - 5 * 86400000LL, kNow), "5 d ago");
  EXPECT_EQ(FormatAgo(0, kNow), "-");
}

TEST(FormatResult, ShortBlockWithoutOptionsOrRawJson) {
  EXPECT_EQ(FormatResult(kSummary),
            "result:\n"
            "  method:     perpixel (start: flat)\n"
            "  steps:      300\n"
            "  final loss: mse 0.001234  total 0.001234\n"
            "  held-out:   rmse 0.04125 on 1 view\n"
            "  resolution: 256 -> 512\n"
            "  time:       19.8 s\n"
            "  files:      dif.png nom.png rgh.png spe.png summary.json\n"
            "warning: 2 non-finite step(s) recovered (rolled back, smaller "
            "step)\n"
            "warning: photo 03.png dropped by registration: 2 tags seen\n");
}

TEST(FormatResult, TrialStepsAndVggShown) {
  const std::string text = FormatResult(
      R"({"method":"materialgan","start":"specular","iterations":400,)"
      R"("trial_iterations":20,"losses":{"mse":0.5,"vgg":1.25,"total":1.75}})");
  EXPECT_NE(text.find("materialgan (start: specular)"), std::string::npos);
  EXPECT_NE(text.find("400 (+20 trial steps)"), std::string::npos);
  EXPECT_NE(text.find("mse 0.5  vgg 1.25  total 1.75"), std::string::npos);
  EXPECT_EQ(text.find("warning"), std::string::npos);
}

TEST(FormatResult, UnreadableSummarySaysSo) {
  EXPECT_EQ(FormatResult("{not json"),
            "result: (summary is not readable JSON)\n");
}

TEST(DescribeJob, FinishedJobShowsTimesDurationAndResult) {
  EXPECT_EQ(DescribeJob(FinishedJob(), kNow),
            "id:          j-0042\n"
            "state:       SUCCEEDED\n"
            "method:      perpixel\n"
            "label:       cards\n"
            "images:      7\n"
            "created:     2026-12-15 09:56:55 UTC (3 min ago)\n"
            "started:     2026-12-15 09:56:56 UTC\n"
            "finished:    2026-12-15 09:59:01 UTC\n"
            "duration:    2m 6s\n" +
                FormatResult(kSummary));
}

TEST(DescribeJob, QueuedJobShowsPositionAndEta) {
  pb::Job job;
  job.set_id("j-7");
  job.set_state(pb::QUEUED);
  job.set_created_unix_ms(kNow - 1000);
  job.set_queue_position(2);
  job.set_eta_seconds(75);
  const std::string text = DescribeJob(job, kNow);
  EXPECT_NE(text.find("queue:       2 job(s) ahead\n"), std::string::npos);
  EXPECT_NE(text.find("eta:         1m 15s\n"), std::string::npos);
  EXPECT_EQ(text.find("duration"), std::string::npos);  // not started
}

TEST(DescribeJob, FailedJobShowsErrorWithCode) {
  pb::Job job;
  job.set_id("j-8");
  job.set_state(pb::FAILED);
  job.set_error("03.png: not a PNG");
  job.set_error_code(pb::JOB_ERROR_INVALID_INPUT);
  EXPECT_NE(DescribeJob(job, kNow).find(
                "error:       03.png: not a PNG [invalid_input]\n"),
            std::string::npos);
}

TEST(DescribeJob, RunningJobShowsProgressAndDurationSoFar) {
  pb::Job job;
  job.set_id("j-9");
  job.set_state(pb::RUNNING);
  job.set_started_unix_ms(kNow - 30000);
  job.mutable_progress()->set_stage("optimise");
  job.mutable_progress()->set_iteration(120);
  job.mutable_progress()->set_budget(300);
  job.set_eta_seconds(45);
  const std::string text = DescribeJob(job, kNow);
  EXPECT_NE(text.find("duration:    30.0 s so far\n"), std::string::npos);
  EXPECT_NE(text.find("progress:    optimise 120/300\n"), std::string::npos);
  EXPECT_NE(text.find("eta:         45.0 s\n"), std::string::npos);
}

TEST(FormatJobTable, AlignedColumnsWithProgressAndEta) {
  pb::Job running;
  running.set_id("j-10");
  running.set_state(pb::RUNNING);
  running.mutable_options()->set_method(pb::MATERIALGAN);
  running.set_created_unix_ms(kNow - 40000);
  running.set_started_unix_ms(kNow - 30000);
  running.mutable_progress()->set_stage("optimise");
  running.mutable_progress()->set_iteration(120);
  running.mutable_progress()->set_budget(300);
  running.set_eta_seconds(45);
  EXPECT_EQ(
      FormatJobTable({FinishedJob(), running}, kNow),
      "ID      STATE      METHOD       LABEL  CREATED    DURATION  PROGRESS  "
      "        ETA\n"
      "j-0042  SUCCEEDED  perpixel     cards  3 min ago  2m 6s     -         "
      "        -\n"
      "j-10    RUNNING    materialgan  -      40 s ago   30.0 s    optimise "
      "120/300  45.0 s\n");
}

TEST(FormatJobTable, LongAndMultibyteLabelsKeepColumnsAligned) {
  pb::Job a = FinishedJob(), b = FinishedJob();
  a.set_label("\xc3\xa9t\xc3\xa9");  // "été": 3 columns, 5 bytes
  b.set_label(std::string(60, 'x'));
  const std::string table = FormatJobTable({a, b}, kNow);
  std::istringstream lines(table);
  std::string header, row_a, row_b;
  std::getline(lines, header);
  std::getline(lines, row_a);
  std::getline(lines, row_b);
  // CREATED starts in the same column on every row.
  const size_t col = header.find("CREATED");
  EXPECT_EQ(row_b.find("3 min ago"), col);
  EXPECT_EQ(row_a.find("3 min ago"), col + 2);  // 2 bytes wider, same columns
  EXPECT_NE(row_b.find(std::string(21, 'x') + "..."), std::string::npos);
}

TEST(TransferProgress, DrawsOnlyWhenEnabled) {
  std::ostringstream off, on;
  TransferProgress quiet("uploading", 2000000, 2, /*enabled=*/false, off);
  quiet.Update(1000000, 1);
  quiet.Finish();
  EXPECT_EQ(off.str(), "");

  TransferProgress shown("uploading", 2000000, 2, /*enabled=*/true, on);
  shown.Update(1000000, 1);
  shown.Update(2000000, 2);  // within 100 ms of the first: not redrawn
  shown.Finish();
  const std::string text = on.str();
  EXPECT_NE(text.find("uploading 1.0/2.0 MB (50%), 1/2 files"),
            std::string::npos);
  EXPECT_NE(text.find("uploading 2.0/2.0 MB (100%), 2/2 files"),
            std::string::npos);
  EXPECT_EQ(text.back(), '\n');
}

TEST(TransferProgress, LineWithRateAndUnknownTotal) {
  std::ostringstream sink;
  TransferProgress p("downloading", 0, 0, false, sink);
  p.Update(4000000, 1);
  EXPECT_EQ(p.Line(2.0), "downloading 4.0 MB, 1 file, 2.0 MB/s");
}

}  // namespace
}  // namespace mg::client
