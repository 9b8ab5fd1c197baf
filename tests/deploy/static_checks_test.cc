// The deployment files against the server contract (tests/deploy/contract.json)
// and against each other; all static, no Docker engine or cluster involved.
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/deploy/deploy_test_util.h"

namespace mg::deploy_test {
namespace {

void ExpectSuccess(const CommandResult& result) {
  EXPECT_EQ(result.exit_code, 0) << result.output;
}

TEST(DeployStatic, DockerfileInstallsThePackageListAndFollowsTheContract) {
  ExpectSuccess(Check("dockerfile"));
}

// Checks a copy of the Dockerfile with `from` replaced by `to`.
CommandResult CheckBrokenDockerfile(const std::string& from,
                                    const std::string& to) {
  TempDir dir;
  std::string text = ReadFile(SourcePath("Dockerfile"));
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from << " not in the Dockerfile";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  WriteFile(dir.path() + "/Dockerfile", text);
  return Check("dockerfile", {dir.path() + "/Dockerfile"});
}

void ExpectProblem(const CommandResult& result, const std::string& message) {
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_NE(result.output.find(message), std::string::npos) << result.output;
}

// The GPU image (docs/deploy.md, "GPU nodes"): a target of its own that the
// default build never needs, on the CUDA LibTorch of a build context, with
// the CPU image's contract.
TEST(DeployStatic, GpuImageIsItsOwnTargetOnTheCudaLibTorch) {
  ExpectProblem(CheckBrokenDockerfile("FROM runtime-base AS runtime\n",
                                      "FROM runtime-cuda AS runtime\n"),
                "must not need a CUDA stage");
  ExpectProblem(
      CheckBrokenDockerfile("    MG_COPIED_LIBRARY_DIRS=/opt/libtorch/lib \\\n",
                            "    "),
      "must skip LibTorch's own libraries");
  ExpectProblem(
      CheckBrokenDockerfile("      -DCMAKE_PREFIX_PATH=/opt/libtorch \\\n", ""),
      "-DCMAKE_PREFIX_PATH=/opt/libtorch");
  ExpectProblem(
      CheckBrokenDockerfile("    MG_DEVICE=cuda\n", "    MG_DEVICE=cpu\n"),
      "MG_DEVICE=cuda");
  ExpectProblem(CheckBrokenDockerfile("FROM runtime-base AS runtime-cuda\n",
                                      "FROM ${BASE_IMAGE} AS runtime-cuda\n"),
                "share one base");
  ExpectProblem(CheckBrokenDockerfile(
                    "COPY --from=build-cuda /src/build-cuda/server/mgserver "
                    "/src/build-cuda/client/mgclient",
                    "COPY --from=build /src/build/server/mgserver "
                    "/src/build/client/mgclient"),
                "stage runtime-cuda copies");
}

TEST(DeployStatic, KubernetesManifestsAgreeWithTheServerAndImage) {
  ExpectSuccess(Check("kubernetes"));
}

TEST(DeployStatic, ComposeWiresServerPrometheusAndGrafanaTogether) {
  ExpectSuccess(Check("compose"));
}

TEST(DeployStatic, EveryQueryParsesAndNamesOnlyContractMetrics) {
  ExpectSuccess(Check("promql"));
}

TEST(DeployStatic, PromtoolAcceptsTheScrapeConfig) {
  ExpectSuccess(RunCommand({"promtool", "check", "config",
                            SourcePath("deploy/prometheus/prometheus.yml")}));
}

TEST(DeployStatic, PromtoolAcceptsTheAlertRules) {
  ExpectSuccess(RunCommand({"promtool", "check", "rules",
                            SourcePath("deploy/prometheus/alerts.yml")}));
}

// Each alert fires on synthetic series built for it and not on a healthy
// instance beside it (tests/deploy/alerts_test.yml).
TEST(DeployStatic, AlertsFireOnlyOnTheirConditions) {
  ExpectSuccess(RunCommand({"promtool", "test", "rules",
                            SourcePath("tests/deploy/alerts_test.yml")}));
}

// The Dockerfile's runtime stage installs what runtime-packages.sh derives
// from the built binaries. This very test binary links LibTorch, OpenCV and
// the rest of mg_io, so its derived list must resolve every library to a
// package, and each package must come from scripts/packages.txt's closure.
TEST(DeployStatic, RuntimePackagesDeriveFromThePackageList) {
  std::vector<std::string> binaries = {
      std::filesystem::read_symlink("/proc/self/exe").string()};
  for (const char* binary : {"server/mgserver", "client/mgclient"}) {
    if (IsExecutable(BinaryPath(binary)))
      binaries.push_back(BinaryPath(binary));
  }
  const CommandResult result = Check("runtime-packages", binaries);
  ExpectSuccess(result);
  EXPECT_NE(result.output.find("libtorch"), std::string::npos)
      << "the engine's LibTorch package is missing from:\n"
      << result.output;
}

}  // namespace
}  // namespace mg::deploy_test
