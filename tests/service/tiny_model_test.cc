// A materialgan job end to end on a tiny random-weight model (made by
// tests/fixtures/make_tiny_model.py at 32^2), through mgclient.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

TEST(TinyModel, MaterialGanJobSucceeds) {
  const std::string root = MakeTempDir("mg-tiny-");
  const std::string model = root + "/model";
  ASSERT_TRUE(MakeTinyModel(model, 7)) << "see " << model << ".log";
  WriteSyntheticCapture(root + "/capture", 3, 32);
  ServerProcess server(root + "/data", {"--model", model});
  ASSERT_TRUE(server.Start()) << server.log_path();

  // One fixed start and a few steps keep this to seconds on a CPU.
  ClientResult r =
      RunClient({"--server", server.address(), "submit", root + "/capture",
                 "--method", "materialgan", "--init", "mean", "--iterations",
                 "3", "--watch", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err << "\n" << r.out;
  const std::string id =
      nlohmann::json::parse(r.out.substr(0, r.out.find('\n'))).at("id");
  ClientResult dl =
      RunClient({"--server", server.address(), "download", id, root + "/out"});
  ASSERT_EQ(dl.exit_code, 0) << dl.err;
  for (const char* map : {"dif.png", "nom.png", "rgh.png", "spe.png"}) {
    EXPECT_TRUE(fs::exists(fs::path(root) / "out" / map)) << map;
  }
  auto summary = nlohmann::json::parse(
      std::ifstream(fs::path(root) / "out" / "summary.json"));
  EXPECT_EQ(summary.at("method"), "materialgan");
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
