// gRPC server limits (issue 25, item 2): the connection flags are checked
// at start-up, a ListJobs page is cut by bytes and continues with its
// token, a summary's dropped-photo warnings are capped and counted, and a
// client that floods pings loses its connection.
#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <set>
#include <thread>

#include "server/config.h"
#include "server/jobs/result_summary.h"
#include "tests/service/harness.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

StatusOr<server::ServerConfig> Parse(std::vector<std::string> args) {
  args.insert(args.begin(), "mgserver");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return server::ParseServerConfig(static_cast<int>(argv.size()), argv.data());
}

TEST(ConnectionFlags, OutOfRangeValuesAreRefusedNamingTheFlag) {
  auto defaults = Parse({});
  ASSERT_TRUE(defaults.ok()) << defaults.status().message();
  EXPECT_EQ(defaults->max_send_message_bytes, 8 << 20);  // docs/api.md
  for (const auto& [flag, value] :
       std::vector<std::pair<std::string, std::string>>{
           {"--max-send-message-bytes", "65536"},
           {"--max-send-message-bytes", "4294967296"},
           {"--max-concurrent-streams", "0"},
           {"--max-connection-idle-seconds", "0"},
           {"--max-connection-age-seconds", "1e9"},
           {"--max-connection-age-grace-seconds", "-1"},
           {"--grpc-max-threads", "2"}}) {
    auto parsed = Parse({flag, value});
    EXPECT_EQ(parsed.status().code(), StatusCode::kInvalidArgument)
        << flag << " " << value;
    EXPECT_THAT(parsed.status().message(), HasSubstr(flag));
  }
  auto set = Parse(
      {"--max-send-message-bytes", "4194304", "--grpc-max-threads", "128"});
  ASSERT_TRUE(set.ok()) << set.status().message();
  EXPECT_EQ(set->max_send_message_bytes, 4 << 20);
  EXPECT_EQ(set->grpc_max_threads, 128);
  // Limits that contradict each other.
  auto watchers = Parse({"--grpc-max-threads", "64"});  // 64 watchers
  EXPECT_THAT(watchers.status().message(), HasSubstr("--tenant-max-watchers"));
  auto share = Parse({"--tenant-max-staging-bytes", "1000"});
  EXPECT_THAT(share.status().message(), HasSubstr("--max-upload-bytes"));
}

TEST(SummaryBound, DroppedPhotoWarningsAreCappedAndCounted) {
  constexpr int kDropped = 100;
  std::vector<PhotoReport> reports(kDropped + 3);
  for (size_t i = 0; i < reports.size(); ++i) {
    reports[i].file = "photo" + std::to_string(i) + ".jpg";
    reports[i].used = i < 3;
    reports[i].reason = std::string(10000, 'r');
  }
  const std::vector<std::string> w = server::DroppedPhotoWarnings(reports);
  ASSERT_EQ(w.size(), size_t{server::kMaxDroppedPhotoWarnings} + 1);
  for (size_t i = 0; i + 1 < w.size(); ++i) {
    EXPECT_LE(w[i].size(), server::kMaxWarningBytes + 3) << i;
    EXPECT_THAT(w[i], HasSubstr("photo" + std::to_string(i + 3) + ".jpg"));
  }
  EXPECT_THAT(
      w.back(),
      HasSubstr(std::to_string(kDropped - server::kMaxDroppedPhotoWarnings) +
                " more"));
  EXPECT_THAT(w.back(), HasSubstr(std::to_string(kDropped) + " in all"));
}

constexpr int64_t kSendLimit = 2 << 20;
constexpr int kLabelBytes = 200 << 10;

TEST(ListJobsPages, AHugePageIsCutByBytesAndContinuesWithItsToken) {
  const std::string root = MakeTempDir("mg-listpage-");
  WriteSyntheticCapture(root + "/capture", 3, 32);
  ServerProcess server(root + "/data",
                       {"--max-send-message-bytes", std::to_string(kSendLimit),
                        "--max-label-bytes", std::to_string(kLabelBytes)});
  ASSERT_TRUE(server.Start()) << server.log_path();
  auto stub = server.Stub();
  // More label bytes than one reply may carry.
  constexpr int kJobs = 12;
  std::set<std::string> submitted;
  for (int i = 0; i < kJobs; ++i) {
    pb::SubmitHeader h;
    *h.mutable_options() = PerPixel(2, 32);
    h.set_label(std::string(kLabelBytes - 4, 'a' + i % 26) +
                std::to_string(1000 + i));
    pb::Job job;
    grpc::Status s =
        SubmitFiles(stub.get(), h, ReadFolder(root + "/capture"), &job);
    ASSERT_TRUE(s.ok()) << s.error_message();
    submitted.insert(job.id());
  }
  std::set<std::string> listed;
  std::string token;
  int pages = 0;
  do {
    auto ctx = Context();
    pb::ListJobsRequest req;
    req.set_page_size(500);
    req.set_page_token(token);
    pb::ListJobsResponse page;
    grpc::Status s = stub->ListJobs(ctx.get(), req, &page);
    ASSERT_TRUE(s.ok()) << s.error_message();
    ASSERT_GT(page.jobs_size(), 0);
    EXPECT_LE(static_cast<int64_t>(page.ByteSizeLong()), kSendLimit);
    for (const pb::Job& j : page.jobs()) {
      EXPECT_TRUE(listed.insert(j.id()).second) << "listed twice: " << j.id();
    }
    token = page.next_page_token();
    ASSERT_LT(++pages, kJobs + 1);
  } while (!token.empty());
  EXPECT_GT(pages, 1);  // 12 x 200 KiB does not fit one 2 MiB reply
  EXPECT_EQ(listed, submitted);
  RemoveTree(root);
}

// An HTTP/2 frame header: 24-bit length, type, flags, stream 0.
std::string Frame(uint8_t type, const std::string& payload) {
  const uint32_t n = static_cast<uint32_t>(payload.size());
  std::string f = {static_cast<char>(n >> 16),
                   static_cast<char>(n >> 8),
                   static_cast<char>(n),
                   static_cast<char>(type),
                   0,
                   0,
                   0,
                   0,
                   0};
  return f + payload;
}

// A client pinging every 20 ms (the server allows one per 10 s: docs/api.md
// "Connections") is sent GOAWAY ENHANCE_YOUR_CALM and cut after
// kMaxPingStrikes bad pings. Raw frames: gRPC's own client will not flood.
TEST(PingFlood, TheFloodingConnectionIsClosed) {
  const std::string root = MakeTempDir("mg-pings-");
  ServerProcess server(root + "/data");
  ASSERT_TRUE(server.Start()) << server.log_path();
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(
      std::stoi(server.address().substr(server.address().rfind(':') + 1))));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  constexpr uint8_t kSettings = 4, kPing = 6, kGoAway = 7;
  constexpr uint8_t kEnhanceYourCalm = 0xb;
  const std::string hello =
      std::string("PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n") + Frame(kSettings, "");
  ASSERT_EQ(send(fd, hello.data(), hello.size(), MSG_NOSIGNAL),
            static_cast<ssize_t>(hello.size()));
  constexpr int kPings = 50;
  for (int i = 0; i < kPings; ++i) {
    const std::string ping = Frame(kPing, std::string(8, static_cast<char>(i)));
    if (send(fd, ping.data(), ping.size(), MSG_NOSIGNAL) < 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Everything the server sent until it closed, or 10 s.
  timeval timeout{10, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  std::string got;
  bool closed = false;
  char buf[4096];
  while (true) {
    const ssize_t n = recv(fd, buf, sizeof(buf), 0);
    if (n <= 0) {
      closed = n == 0 || errno == ECONNRESET;
      break;
    }
    got.append(buf, static_cast<size_t>(n));
  }
  close(fd);
  EXPECT_TRUE(closed) << "the server kept a ping-flooding connection open";
  bool goaway = false;
  for (size_t at = 0; at + 9 <= got.size();) {
    const size_t len = (static_cast<uint8_t>(got[at]) << 16) |
                       (static_cast<uint8_t>(got[at + 1]) << 8) |
                       static_cast<uint8_t>(got[at + 2]);
    if (static_cast<uint8_t>(got[at + 3]) == kGoAway && len >= 8 &&
        at + 9 + 8 <= got.size()) {
      goaway =
          goaway || static_cast<uint8_t>(got[at + 9 + 7]) == kEnhanceYourCalm;
    }
    at += 9 + len;
  }
  EXPECT_TRUE(goaway) << "no GOAWAY ENHANCE_YOUR_CALM among " << got.size()
                      << " bytes";
  // Other clients are served as before.
  auto ctx = Context();
  pb::ServerInfo info;
  EXPECT_TRUE(server.Stub()->GetServerInfo(ctx.get(), {}, &info).ok());
  RemoveTree(root);
}

}  // namespace
}  // namespace mg::testing
