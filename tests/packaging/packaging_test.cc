// Installing mgserve: a client-only build (MG_CLIENT_ONLY) in a clean folder
// without LibTorch or OpenCV, its install tree and its Debian package run
// from a temporary root; the full build's install tree, where every tool
// has --version, a man page and completions; the generated bash completion.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "generated/version.h"
#include "tests/packaging/run.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;

const char* const kTools[] = {"mgclient",   "mgserver",  "mgrecon", "mgrender",
                              "mgregister", "mgmodel",   "mgcost",  "mgsample",
                              "mgbench",    "mgloadtest"};

std::string Read(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string VersionLine(const std::string& tool) {
  return tool + " " + kVersion + "\n";
}

// The files an install of `tool` puts under `prefix`.
std::vector<fs::path> InstalledFiles(const fs::path& prefix,
                                     const std::string& tool) {
  return {prefix / "bin" / tool, prefix / "share/man/man1" / (tool + ".1"),
          prefix / "share/bash-completion/completions" / tool,
          prefix / "share/zsh/site-functions" / ("_" + tool)};
}

TEST(ClientOnly, BuildsInstallsAndPackagesWithoutLibTorch) {
  // A fixed folder, emptied first: the paths stay the same from run to run.
  const fs::path root = fs::path(MG_BINARY_DIR) / "packaging/client-only";
  const fs::path build = root / "build", prefix = root / "prefix",
                 packages = root / "packages", deb_root = root / "root";
  fs::remove_all(root);
  RunResult configure =
      RunCommand("cmake -S " + Quoted(MG_SOURCE_DIR) + " -B " + Quoted(build) +
                 " -G Ninja -DCMAKE_BUILD_TYPE=Release -DMG_CLIENT_ONLY=ON");
  ASSERT_EQ(configure.exit_code, 0) << configure.output;
  const std::string cache = Read(build / "CMakeCache.txt");
  for (const char* engine_package : {"Torch_DIR", "OpenCV_DIR", "GTest_DIR"})
    EXPECT_EQ(cache.find(engine_package), std::string::npos)
        << "a client-only build looked for " << engine_package;

  const auto start = std::chrono::steady_clock::now();
  RunResult built = RunCommand("cmake --build " + Quoted(build));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  ASSERT_EQ(built.exit_code, 0) << built.output;
  std::printf("client-only build took %.0f s\n", seconds);
  RecordProperty("build_seconds", static_cast<int>(seconds));
  RunResult version =
      RunCommand(Quoted((build / "client/mgclient").string()) + " --version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_EQ(version.output, VersionLine("mgclient"));

  RunResult install = RunCommand("cmake --install " + Quoted(build) +
                                 " --prefix " + Quoted(prefix));
  ASSERT_EQ(install.exit_code, 0) << install.output;
  for (const fs::path& file : InstalledFiles(prefix, "mgclient"))
    EXPECT_TRUE(fs::is_regular_file(file)) << file;
  EXPECT_TRUE(fs::is_regular_file(
      prefix / "share/mgserve/proto/materialgan/v1/materialgan.proto"));
  EXPECT_NE(Read(prefix / "share/man/man1/mgclient.1")
                .find("mgclient \\- submit captures to mgserver"),
            std::string::npos);

  RunResult pack = RunCommand("cd " + Quoted(build) + " && cpack -G DEB -B " +
                              Quoted(packages));
  ASSERT_EQ(pack.exit_code, 0) << pack.output;
  fs::path deb;
  for (const auto& entry : fs::directory_iterator(packages))
    if (entry.path().filename().string().rfind("mgserve-client_", 0) == 0)
      deb = entry.path();
  ASSERT_FALSE(deb.empty()) << pack.output;
  RunResult fields =
      RunCommand("dpkg-deb -f " + Quoted(deb) + " Package Depends");
  EXPECT_NE(fields.output.find("Package: mgserve-client"), std::string::npos)
      << fields.output;
  EXPECT_NE(fields.output.find("libgrpc++"), std::string::npos)
      << "the package does not declare its gRPC library: " << fields.output;
  RunResult unpack =
      RunCommand("dpkg -x " + Quoted(deb) + " " + Quoted(deb_root));
  ASSERT_EQ(unpack.exit_code, 0) << unpack.output;
  for (const fs::path& file : InstalledFiles(deb_root / "usr", "mgclient"))
    EXPECT_TRUE(fs::is_regular_file(file)) << file;
  RunResult unpacked = RunCommand(
      Quoted((deb_root / "usr/bin/mgclient").string()) + " --version");
  EXPECT_EQ(unpacked.exit_code, 0);
  EXPECT_EQ(unpacked.output, VersionLine("mgclient"));
  fs::remove_all(root);
}

TEST(Install, EveryToolHasVersionManPageAndCompletions) {
  const fs::path prefix = fs::path(MG_BINARY_DIR) / "packaging/full-install";
  fs::remove_all(prefix);
  RunResult install = RunCommand("cmake --install " + Quoted(MG_BINARY_DIR) +
                                 " --prefix " + Quoted(prefix));
  ASSERT_EQ(install.exit_code, 0) << install.output;
  for (const std::string tool : kTools) {
    for (const fs::path& file : InstalledFiles(prefix, tool))
      EXPECT_TRUE(fs::is_regular_file(file)) << file;
    RunResult version =
        RunCommand(Quoted((prefix / "bin" / tool).string()) + " --version");
    EXPECT_EQ(version.exit_code, 0) << tool;
    EXPECT_EQ(version.output, VersionLine(tool));
  }
  fs::remove_all(prefix);
}

// What the generated bash completion offers for the words typed so far
// (the last one is being completed), one per line.
std::string Complete(const std::string& words) {
  const std::string script =
      std::string(MG_BINARY_DIR) + "/share/bash/mgclient";
  const std::string program = "source " + Quoted(script) + "; COMP_WORDS=(" +
                              words +
                              "); COMP_CWORD=$((${#COMP_WORDS[@]} - 1));"
                              " _mg_mgclient; printf '%s\\n' "
                              "\"${COMPREPLY[@]}\"";
  return RunCommand("bash -c " + Quoted(program)).output;
}

TEST(Completion, BashOffersSubcommandsFlagsAndChoices) {
  EXPECT_EQ(Complete("mgclient su"), "submit\n");
  EXPECT_EQ(Complete("mgclient --js"), "--json\n");
  EXPECT_EQ(Complete("mgclient submit --me"), "--method\n");
  EXPECT_EQ(Complete("mgclient submit --method ''"), "perpixel\nmaterialgan\n");
  EXPECT_EQ(Complete("mgclient download --fin"), "--final-only\n");
  // A subcommand's flags are not offered for another one.
  EXPECT_EQ(Complete("mgclient get --fin"), "\n");
}

TEST(Completion, ZshScriptsParse) {
  for (const std::string tool : kTools) {
    const fs::path script =
        fs::path(MG_BINARY_DIR) / "share/zsh" / ("_" + tool);
    RunResult check = RunCommand("zsh -n " + Quoted(script.string()));
    EXPECT_EQ(check.exit_code, 0) << script << ": " << check.output;
  }
}

}  // namespace
}  // namespace mg::testing
