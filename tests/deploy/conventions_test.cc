// The deployment conventions (check_deploy.py conventions), for the
// single-replica, the scale-out and the GPU manifests alike: requests =
// limits, as docs/deploy.md's table says, a PodDisruptionBudget, a pinned
// image through kustomize, no service account token, the Pod Security
// Standards' restricted profile, a NetworkPolicy (gRPC open and metrics for
// Prometheus; PostgreSQL for the replicas only); compose services with
// limits, no capabilities, no-new-privileges and health-gated start. The
// repository passes; a copy with one convention broken fails, naming it.
#include <gtest/gtest.h>

#include <string>

#include "tests/deploy/deploy_test_util.h"

namespace mg::deploy_test {
namespace {

TEST(DeployConventions, RepositoryFollowsThem) {
  const CommandResult result = Check("conventions");
  EXPECT_EQ(result.exit_code, 0) << result.output;
}

// Copies deploy/, docs/deploy.md and the contract, replaces `from` by `to` in
// FILE (relative to the copy) and runs the check on the copy.
CommandResult CheckBroken(const std::string& file, const std::string& from,
                          const std::string& to) {
  TempDir dir;
  EXPECT_EQ(RunCommand({"mkdir", "-p", dir.path() + "/tests/deploy"}).exit_code,
            0);
  EXPECT_EQ(
      RunCommand({"cp", "-r", SourcePath("deploy"), dir.path()}).exit_code, 0);
  EXPECT_EQ(RunCommand({"mkdir", "-p", dir.path() + "/docs"}).exit_code, 0);
  EXPECT_EQ(
      RunCommand({"cp", SourcePath("docs/deploy.md"), dir.path() + "/docs/"})
          .exit_code,
      0);
  EXPECT_EQ(RunCommand({"cp", SourcePath("tests/deploy/contract.json"),
                        dir.path() + "/tests/deploy/"})
                .exit_code,
            0);
  const std::string target = dir.path() + "/" + file;
  std::string text = ReadFile(target);
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from << " not in " << file;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  WriteFile(target, text);
  return RunCommand({"/usr/bin/python3",
                     SourcePath("tests/deploy/check_deploy.py"), dir.path(),
                     "conventions"});
}

void ExpectFailure(const CommandResult& result, const std::string& message) {
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_NE(result.output.find(message), std::string::npos) << result.output;
}

TEST(DeployConventions, EachBrokenConventionIsReported) {
  ExpectFailure(CheckBroken("deploy/kubernetes/deployment.yaml",
                            "      automountServiceAccountToken: false\n", ""),
                "automountServiceAccountToken must be false");
  ExpectFailure(CheckBroken("deploy/kubernetes/deployment.yaml",
                            "          image: mgserve\n",
                            "          image: mgserve:latest\n"),
                "carries a tag");
  ExpectFailure(CheckBroken("deploy/kubernetes/kustomization.yaml",
                            "newTag: \"0.1.0\"", "newTag: latest"),
                "other than latest");
  ExpectFailure(
      CheckBroken("deploy/kubernetes/deployment.yaml",
                  "              cpu: \"4\"\n              memory: 8Gi",
                  "              cpu: \"4\"\n              memory: 4Gi"),
      "must equal the limit");
  ExpectFailure(CheckBroken("deploy/kubernetes/pdb.yaml", "maxUnavailable: 1",
                            "maxUnavailable: 0"),
                "PodDisruptionBudget with maxUnavailable: 1");
  ExpectFailure(CheckBroken("deploy/kubernetes/networkpolicy.yaml",
                            "          port: 50051", "          port: 9464"),
                "opens [9464] to everyone");
  ExpectFailure(CheckBroken("deploy/kubernetes/networkpolicy.yaml",
                            "app.kubernetes.io/name: prometheus",
                            "app.kubernetes.io/name: anyone"),
                "sources other than Prometheus");
  ExpectFailure(
      CheckBroken("deploy/compose.yaml",
                  "      mgserver:\n        condition: service_healthy",
                  "      mgserver:\n        condition: service_started"),
      "must wait for mgserver to be healthy");
  ExpectFailure(CheckBroken("deploy/compose.yaml", "    cap_drop: [ALL]\n", ""),
                "cap_drop must be [ALL]");
  ExpectFailure(
      CheckBroken("deploy/compose.yaml",
                  "    security_opt: [\"no-new-privileges:true\"]\n", ""),
      "no-new-privileges");
  ExpectFailure(
      CheckBroken("deploy/compose.yaml", "          memory: 8g\n", ""),
      "no cpus and memory limits");
}

TEST(DeployConventions, ScaleOutFollowsThemToo) {
  const std::string dir = "deploy/kubernetes/scale-out/";
  ExpectFailure(
      CheckBroken(dir + "deployment.yaml",
                  "              cpu: \"4\"\n              memory: 8Gi",
                  "              cpu: \"4\"\n              memory: 4Gi"),
      "memory request 4Gi must equal the limit 8Gi");
  ExpectFailure(CheckBroken(dir + "postgres.yaml",
                            "      automountServiceAccountToken: false\n", ""),
                "StatefulSet mgserve-postgres: automountServiceAccountToken");
  ExpectFailure(CheckBroken(dir + "kustomization.yaml",
                            "newTag: \"15.10-bookworm\"", "newTag: latest"),
                "must pin postgres");
  ExpectFailure(
      CheckBroken(dir + "postgres.yaml",
                  "            allowPrivilegeEscalation: false\n", ""),
      "allowPrivilegeEscalation: false");
  ExpectFailure(
      CheckBroken(dir + "postgres.yaml", "          type: RuntimeDefault",
                  "          type: Unconfined"),
      "seccompProfile RuntimeDefault");
  ExpectFailure(CheckBroken(dir + "networkpolicy.yaml",
                            "app.kubernetes.io/name: mgserve\n      ports",
                            "app.kubernetes.io/name: anyone\n      ports"),
                "sources other than mgserve");
  ExpectFailure(
      CheckBroken(dir + "kustomization.yaml", "  - networkpolicy.yaml\n", ""),
      "StatefulSet mgserve-postgres: needs one NetworkPolicy");
  ExpectFailure(CheckBroken(dir + "deployment.yaml",
                            "-f deploy/kubernetes/networkpolicy.yaml", ""),
                "apply instructions omit networkpolicy.yaml");
}

// The GPU overlay is rendered (its patches applied to deploy/kubernetes)
// and must still ask for whole GPUs on the CUDA image.
TEST(DeployConventions, GpuOverlayRunsTheCudaImageOnWholeGpus) {
  const std::string file = "deploy/kubernetes-gpu/kustomization.yaml";
  ExpectFailure(
      CheckBroken(file, "newTag: \"0.1.0-cuda\"", "newTag: \"0.1.0\""),
      "must name the CUDA image (-cuda)");
  ExpectFailure(CheckBroken(file, "          - key: nvidia.com/gpu\n",
                            "          - key: example.com/other\n"),
                "must tolerate the nvidia.com/gpu taint");
  ExpectFailure(
      CheckBroken(file, "resources/limits/nvidia.com~1gpu\n        value: 1\n",
                  "resources/limits/nvidia.com~1gpu\n        value: 0\n"),
      "needs a whole nvidia.com/gpu limit");
  ExpectFailure(
      CheckBroken(file,
                  "resources/requests/nvidia.com~1gpu\n        value: 1\n",
                  "resources/requests/nvidia.com~1gpu\n        value: 2\n"),
      "request must equal the limit");
  // The base's conventions hold in the overlay too.
  ExpectFailure(CheckBroken("deploy/kubernetes/deployment.yaml",
                            "      automountServiceAccountToken: false\n", ""),
                "deploy/kubernetes-gpu: Deployment mgserve: "
                "automountServiceAccountToken must be false");
}

TEST(DeployConventions, DocumentedResourcesMatchTheManifests) {
  ExpectFailure(
      CheckBroken(
          "docs/deploy.md",
          "`deploy/kubernetes/scale-out/postgres.yaml` | `postgres` | 2 "
          "| 2Gi |",
          "`deploy/kubernetes/scale-out/postgres.yaml` | `postgres` | 2 "
          "| 1Gi |"),
      "resources table does not say");
}

}  // namespace
}  // namespace mg::deploy_test
