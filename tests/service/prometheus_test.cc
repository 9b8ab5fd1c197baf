// The text exposition of the small Prometheus client: HELP/TYPE lines,
// cumulative histogram buckets, label escaping, removal of series.
#include "server/metrics/prometheus.h"

#include <gtest/gtest.h>

namespace mg::prom {
namespace {

TEST(Prometheus, HistogramBucketsAreCumulative) {
  Registry r;
  auto& h = BuildHistogram()
                .Name("t_seconds")
                .Help("h")
                .Register(r)
                .Add({}, BucketBoundaries{1, 2});
  for (double v : {0.5, 1.0, 1.5, 3.0}) h.Observe(v);
  const std::string text = r.Serialize();
  // le=1 holds 0.5 and 1.0 (upper bounds are inclusive); le=2 adds 1.5.
  EXPECT_NE(text.find("t_seconds_bucket{le=\"1\"} 2\n"), std::string::npos);
  EXPECT_NE(text.find("t_seconds_bucket{le=\"2\"} 3\n"), std::string::npos);
  EXPECT_NE(text.find("t_seconds_bucket{le=\"+Inf\"} 4\n"), std::string::npos);
  EXPECT_NE(text.find("t_seconds_sum 6\n"), std::string::npos);
  EXPECT_NE(text.find("t_seconds_count 4\n"), std::string::npos);
  EXPECT_NE(text.find("# TYPE t_seconds histogram\n"), std::string::npos);
}

TEST(Prometheus, LabelsEscapedAndSeriesRemovable) {
  Registry r;
  auto& g = BuildGauge().Name("g").Help("x").Register(r);
  g.Add({{"job", "a\"b\\c"}}).Set(2);
  g.Add({{"job", "gone"}}).Set(1);
  g.Remove({{"job", "gone"}});
  const std::string text = r.Serialize();
  EXPECT_NE(text.find("g{job=\"a\\\"b\\\\c\"} 2\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("gone"), std::string::npos);
  auto& c = BuildCounter().Name("c_total").Help("x").Register(r).Add({});
  c.Increment(-5);  // counters never go down
  c.Increment(2);
  EXPECT_EQ(c.Value(), 2);
  EXPECT_EQ(FormatValue(1.0 / 0.0), "+Inf");
}

}  // namespace
}  // namespace mg::prom
