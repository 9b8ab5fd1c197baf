// The Grafana dashboard as Grafana reads it: valid JSON, panels that do not
// overlap, variables that exist, and the views the issue asks for. Which
// metrics the queries name is checked by check_deploy.py (promql).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "tests/deploy/deploy_test_util.h"

namespace mg::deploy_test {
namespace {

using nlohmann::json;

json LoadDashboard() {
  const std::string text =
      ReadFile(SourcePath("deploy/grafana/dashboards/mgserve.json"));
  return json::parse(text, nullptr, /*allow_exceptions=*/false);
}

std::vector<std::string> Queries(const json& dashboard) {
  std::vector<std::string> queries;
  for (const json& panel : dashboard["panels"]) {
    for (const json& target : panel["targets"]) {
      queries.push_back(target.value("expr", ""));
    }
  }
  return queries;
}

bool AnyQueryMatches(const json& dashboard, const std::string& pattern) {
  const std::regex re(pattern);
  for (const std::string& query : Queries(dashboard)) {
    if (std::regex_search(query, re)) return true;
  }
  return false;
}

TEST(Dashboard, ParsesAndIdentifiesItself) {
  const json dashboard = LoadDashboard();
  ASSERT_FALSE(dashboard.is_discarded()) << "mgserve.json is not valid JSON";
  EXPECT_EQ(dashboard.value("uid", ""), "mgserve");
  EXPECT_FALSE(dashboard.value("title", "").empty());
  ASSERT_TRUE(dashboard["panels"].is_array());
  EXPECT_FALSE(dashboard["panels"].empty());
}

TEST(Dashboard, PanelsHaveUniqueIdsQueriesAndDisjointPlaces) {
  const json dashboard = LoadDashboard();
  ASSERT_FALSE(dashboard.is_discarded());
  std::set<int> ids;
  std::vector<json> places;
  for (const json& panel : dashboard["panels"]) {
    const std::string title = panel.value("title", "?");
    EXPECT_TRUE(ids.insert(panel.value("id", -1)).second)
        << "duplicate panel id in " << title;
    ASSERT_TRUE(panel["targets"].is_array() && !panel["targets"].empty())
        << title << " has no query";
    std::set<std::string> ref_ids;
    for (const json& target : panel["targets"]) {
      EXPECT_FALSE(target.value("expr", "").empty()) << title;
      EXPECT_TRUE(ref_ids.insert(target.value("refId", "")).second)
          << title << " repeats a refId";
    }
    const json& place = panel["gridPos"];
    ASSERT_TRUE(place.is_object()) << title;
    EXPECT_LE(place.value("x", 0) + place.value("w", 0), 24) << title;
    for (const json& other : places) {
      const bool apart = place["x"].get<int>() + place["w"].get<int>() <=
                             other["x"].get<int>() ||
                         other["x"].get<int>() + other["w"].get<int>() <=
                             place["x"].get<int>() ||
                         place["y"].get<int>() + place["h"].get<int>() <=
                             other["y"].get<int>() ||
                         other["y"].get<int>() + other["h"].get<int>() <=
                             place["y"].get<int>();
      EXPECT_TRUE(apart) << title << " overlaps another panel";
    }
    places.push_back(place);
  }
}

// Every $variable a query or title uses is defined (Grafana's own $__*
// variables aside), so no panel silently queries a literal "$name".
TEST(Dashboard, UsesOnlyDefinedVariables) {
  const json dashboard = LoadDashboard();
  ASSERT_FALSE(dashboard.is_discarded());
  std::set<std::string> defined;
  for (const json& variable : dashboard["templating"]["list"]) {
    defined.insert(variable.value("name", ""));
  }
  const std::regex variable_use(R"(\$(\w+))");
  for (const json& panel : dashboard["panels"]) {
    std::vector<std::string> texts = {panel.value("title", "")};
    for (const json& target : panel["targets"]) texts.push_back(target["expr"]);
    for (const std::string& text : texts) {
      for (std::sregex_iterator it(text.begin(), text.end(), variable_use), end;
           it != end; ++it) {
        const std::string name = (*it)[1];
        if (name.rfind("__", 0) == 0) continue;
        EXPECT_TRUE(defined.count(name)) << "$" << name << " in: " << text;
      }
    }
  }
}

TEST(Dashboard, ShowsTheViewsOperatorsNeed) {
  const json dashboard = LoadDashboard();
  ASSERT_FALSE(dashboard.is_discarded());
  EXPECT_TRUE(AnyQueryMatches(dashboard, R"(\bmg_queue_depth\b)"))
      << "queue depth";
  EXPECT_TRUE(AnyQueryMatches(dashboard, R"(rate\(mg_jobs_finished_total\b)"))
      << "throughput";
  for (const char* quantile : {"0.5", "0.9", "0.99"}) {
    EXPECT_TRUE(AnyQueryMatches(
        dashboard,
        std::string(R"(histogram_quantile\()") + quantile +
            R"(, sum by \(le\) \(rate\(mg_job_duration_seconds_bucket)"))
        << "job duration p" << quantile;
  }
  EXPECT_TRUE(AnyQueryMatches(dashboard, R"(\bmg_job_loss\{)"))
      << "loss curves of running jobs";
  EXPECT_TRUE(AnyQueryMatches(
      dashboard, R"(mg_workers_busy\{[^}]*\}\) / sum\(mg_workers\{)"))
      << "worker utilisation";
}

}  // namespace
}  // namespace mg::deploy_test
