// mgclient: submit captures to mgserver, follow jobs, fetch results.
#include <CLI/CLI.hpp>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "client/commands.h"
#include "client/display_width.h"
#include "client/error_output.h"
#include "client/exit_codes.h"
#include "client/flag_values.h"
#include "client/info_command.h"
#include "client/terminal.h"
#include "generated/version.h"

namespace {

std::string EnvOr(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? v : fallback;
}

// An old spelling that keeps working: it sets the same value, is left out
// of --help and says on stderr what to write instead.
template <typename T>
void AddDeprecatedAlias(CLI::App* app, const std::string& old_name, T* value,
                        const std::string& note) {
  app->add_option(old_name, *value)
      ->group("")
      ->each([old_name, note](const std::string&) {
        std::cerr << "mgclient: " << old_name << " is deprecated: " << note
                  << "\n";
      });
}

// Whether --json is among the words (also when parsing failed before it).
bool JsonRequested(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--json") == 0) return true;
  return false;
}

int UsageError(const std::string& message, bool json) {
  mg::client::PrintError(
      "", mg::client::LocalError(grpc::StatusCode::INVALID_ARGUMENT, message),
      json);
  return mg::client::kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mg::client;
  UseUtf8CharacterWidths();
  WatchWindowSize();  // progress lines fit the terminal after a resize
  CLI::App app{"mgclient: talk to an mgserver (MaterialGAN reconstructions)"};
  app.footer(kExitCodeHelp);
  app.require_subcommand(1);
  app.fallthrough();  // global flags may follow the subcommand
  app.set_version_flag("--version", std::string("mgclient ") + mg::kVersion);

  ConnectionOptions conn;
  conn.server = EnvOr("MG_SERVER", conn.server);
  conn.token = EnvOr("MG_TOKEN", "");
  std::string token_file;
  bool json = false;
  app.add_option("--server", conn.server, "HOST:PORT (env MG_SERVER)")
      ->type_name("HOST:PORT")
      ->capture_default_str();
  auto* token = app.add_option("--token", conn.token,
                               "bearer token (env MG_TOKEN; visible in ps: "
                               "prefer --token-file)")
                    ->type_name("TOKEN");
  app.add_option("--token-file", token_file,
                 "read the bearer token from FILE's first line")
      ->type_name("FILE")
      ->excludes(token);
  app.add_option("--tls-ca", conn.tls_ca, "PEM roots; connect with TLS")
      ->type_name("FILE");
  app.add_flag("--tls", conn.tls, "connect with TLS (system roots)");
  app.add_option("--timeout", conn.timeout_s, "seconds for unary calls")
      ->capture_default_str();
  app.add_flag("--json", json,
               "JSON output, one object per line (errors too: "
               "{\"error\":{\"code\",\"reason\",\"message\"}})");
  bool quiet = false;
  app.add_flag("--quiet", quiet,
               "no progress on stderr (uploads, downloads, watch bar)");

  SubmitArgs submit;
  std::string method = "materialgan", init = "adaptive";
  std::vector<std::string> refine_words;
  auto* sub = app.add_subcommand("submit", "upload a capture and queue a job");
  sub->add_option("inputs", submit.inputs,
                  "capture folder (NN.png + calibration txt), or photo files")
      ->type_name("DIR|FILE")
      ->required();
  sub->add_option("--method", method, "perpixel | materialgan")
      ->check(CLI::IsMember({"perpixel", "materialgan"}))
      ->capture_default_str();
  sub->add_option("--init", init,
                  "adaptive | paper | public | mean | specular | random | "
                  "const")
      ->check(CLI::IsMember({"adaptive", "paper", "public", "mean", "specular",
                             "random", "const"}))
      ->capture_default_str();
  int iterations = 0, max_iterations = 0, working_resolution = 0, holdout = 0;
  int refine_iterations = 0, turntable_frames = 0;
  uint64_t seed = 0;
  double time_budget = 0;
  sub->add_option("--iterations", iterations, "steps per start (0: adaptive)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--max-iterations", max_iterations, "adaptive cap")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--time-budget", time_budget, "seconds (0: none)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--working-resolution", working_resolution,
                  "per-pixel working size, as in mgrecon (0: the server's)")
      ->check(CLI::NonNegativeNumber);
  AddDeprecatedAlias(sub, "--resolution", &working_resolution,
                     "write --working-resolution (in mgrecon --resolution "
                     "is the output size)");
  sub->add_option("--refine", refine_words,
                  "refinement resolutions as in mgrecon, e.g. 512,1024 (0: "
                  "none)")
      ->type_name("LIST");
  sub->add_option("--refine-iterations", refine_iterations, "per resolution");
  sub->add_option("--holdout", holdout, "leave the last K views out");
  sub->add_option("--seed", seed, "random seed");
  sub->add_option("--turntable-frames", turntable_frames,
                  "frames of a relit turntable video, turntable.mp4 (0: none)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--frame-size-cm", submit.frame_size_cm,
                  "raw photos: outer extent of the marker ring");
  sub->add_option("--frame-depth-cm", submit.frame_depth_cm,
                  "raw photos: material plane below the markers");
  sub->add_option("--label", submit.label, "free text shown by list")
      ->type_name("LABEL");
  sub->add_option("--idempotency-key", submit.idempotency_key,
                  "resubmitting with the same key returns the first job")
      ->type_name("KEY");
  sub->add_flag("--watch", submit.watch, "follow the job until it ends");

  std::string id, dir, service;
  ListArgs list_args;
  bool final_only = false;
  auto* watch = app.add_subcommand("watch", "follow a job's progress");
  watch->add_option("id", id)->type_name("ID")->required();
  auto* get = app.add_subcommand("get", "show a job");
  get->add_option("id", id)->type_name("ID")->required();
  auto* list = app.add_subcommand("list", "list your jobs, newest first");
  list->add_option("--state", list_args.state, "only jobs in this state")
      ->check(CLI::IsMember(
          {"queued", "running", "succeeded", "failed", "cancelled"},
          CLI::ignore_case));
  list->add_option("--label", list_args.label, "only jobs with this label")
      ->type_name("LABEL");
  list->add_option("--limit", list_args.limit, "at most this many");
  auto* cancel = app.add_subcommand("cancel", "cancel a job in any state");
  cancel->add_option("id", id)->type_name("ID")->required();
  auto* download = app.add_subcommand("download", "fetch a job's results");
  download->add_option("id", id)->type_name("ID")->required();
  download->add_option("dir", dir, "output folder")
      ->type_name("DIR")
      ->required();
  download->add_flag("--final-only", final_only,
                     "only the final maps and summary.json");
  auto* del = app.add_subcommand("delete", "delete a job and its files");
  del->add_option("id", id)->type_name("ID")->required();
  auto* purge =
      app.add_subcommand("delete-all", "delete every job of your tenant");
  bool yes = false;
  purge->add_flag("--yes", yes, "confirm")->required();
  auto* health = app.add_subcommand("health", "exit 0 when the server serves");
  auto* info = app.add_subcommand(
      "info", "server version, model, methods and submission limits");
  health->add_option("--service", service, "service name (empty: server)")
      ->type_name("NAME");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0 || !JsonRequested(argc, argv)) {
      const int rc = app.exit(e);  // --help, --version, or the error
      return rc == 0 ? kExitOk : kExitUsage;
    }
    return UsageError(e.what(), true);
  }
  if (!token_file.empty()) {
    std::string error;
    if (!ReadTokenFile(token_file, &conn.token, &error))
      return UsageError("--token-file: " + error, json);
  }

  Connection c(conn);
  if (sub->parsed()) {
    std::vector<int> refine;
    std::string error;
    if (!ParseResolutionList(refine_words, &refine, &error))
      return UsageError("--refine: " + error, json);
    if (refine_words.size() > 1) {
      std::cerr << "mgclient: --refine with spaces is deprecated: write "
                   "--refine 512,1024 (as mgrecon)\n";
    }
    pb::JobOptions& o = submit.options;
    o.set_method(method == "perpixel" ? pb::PERPIXEL : pb::MATERIALGAN);
    std::string upper = init;
    for (char& ch : upper) ch = static_cast<char>(toupper(ch));
    pb::InitMode mode = pb::ADAPTIVE;
    pb::InitMode_Parse(upper, &mode);
    o.set_init(mode);
    o.set_iterations(iterations);
    o.set_max_iterations(max_iterations);
    o.set_time_budget_s(time_budget);
    o.set_working_resolution(working_resolution);
    for (int r : refine) o.add_refine_resolutions(r);
    o.set_refine_iterations(refine_iterations);
    o.set_holdout(holdout);
    o.set_seed(seed);
    o.set_turntable_frames(turntable_frames);
    submit.quiet = quiet;
    return Submit(c, submit, json);
  }
  if (watch->parsed()) return Watch(c, id, json, quiet);
  if (get->parsed()) return Get(c, id, json);
  if (list->parsed()) return List(c, list_args, json);
  if (cancel->parsed()) return Cancel(c, id, json);
  if (download->parsed()) return Download(c, id, dir, final_only, json, quiet);
  if (del->parsed()) return Delete(c, id, json);
  if (purge->parsed()) return DeleteTenant(c, json);
  if (health->parsed()) return Health(c, service, json);
  if (info->parsed()) return Info(c, json);
  return kExitUsage;
}
