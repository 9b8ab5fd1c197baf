// gRPC server reflection, as grpcurl uses it: a client with no generated
// code (tests/service/reflection_client.py) lists the services, fetches the
// API's descriptor from the server and calls GetServerInfo through it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "tests/service/harness.h"

namespace mg::testing {
namespace {

std::string Output(const std::string& command, int* exit_code) {
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"),
                                             pclose);
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof(buf), pipe.get())) out.append(buf, n);
  *exit_code = pclose(pipe.release());
  return out;
}

TEST(Reflection, AClientWithoutGeneratedCodeCallsGetServerInfo) {
  const std::string root = MakeTempDir("mg-reflection-");
  ServerProcess server(root + "/data");
  ASSERT_TRUE(server.Start()) << server.log_path();
  int rc = -1;
  const std::string out = Output(
      "/usr/bin/python3 " + std::string(MG_SOURCE_DIR) +
          "/tests/service/reflection_client.py " + server.address() + " 2>&1",
      &rc);
  ASSERT_EQ(rc, 0) << out;
  const nlohmann::json answer = nlohmann::json::parse(out);
  const auto services = answer.at("services");
  EXPECT_NE(
      std::find(services.begin(), services.end(), "materialgan.v1.MaterialGan"),
      services.end())
      << out;
  EXPECT_NE(
      std::find(services.begin(), services.end(), "grpc.health.v1.Health"),
      services.end())
      << out;
  // Every RPC of the proto, as the server describes itself.
  EXPECT_EQ(
      answer.at("methods"),
      nlohmann::json::array({"SubmitJob", "WatchJob", "GetJob", "ListJobs",
                             "CancelJob", "DownloadResults", "DeleteJob",
                             "DeleteTenantData", "GetServerInfo"}));
  EXPECT_FALSE(
      answer.at("server_info").at("version").get<std::string>().empty());
  EXPECT_EQ(answer.at("server_info").at("store"), "sqlite");
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
