// mgclient: submit captures to mgserver, follow jobs, fetch results.
#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>

#include "client/commands.h"
#include "client/exit_codes.h"
#include "client/info_command.h"
#include "generated/version.h"

namespace {

std::string EnvOr(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? v : fallback;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mg::client;
  CLI::App app{"mgclient: talk to an mgserver (MaterialGAN reconstructions)"};
  app.footer(kExitCodeHelp);
  app.require_subcommand(1);
  app.fallthrough();  // global flags may follow the subcommand
  app.set_version_flag("--version", std::string("mgclient ") + mg::kVersion);

  ConnectionOptions conn;
  conn.server = EnvOr("MG_SERVER", conn.server);
  conn.token = EnvOr("MG_TOKEN", "");
  bool json = false;
  app.add_option("--server", conn.server, "HOST:PORT (env MG_SERVER)")
      ->capture_default_str();
  app.add_option("--token", conn.token, "bearer token (env MG_TOKEN)");
  app.add_option("--tls-ca", conn.tls_ca, "PEM roots; connect with TLS");
  app.add_flag("--tls", conn.tls, "connect with TLS (system roots)");
  app.add_option("--timeout", conn.timeout_s, "seconds for unary calls")
      ->capture_default_str();
  app.add_flag("--json", json, "JSON output, one object per line");
  bool quiet = false;
  app.add_flag("--quiet", quiet,
               "no progress on stderr (uploads, downloads, watch bar)");

  SubmitArgs submit;
  std::string method = "materialgan", init = "adaptive";
  std::vector<int> refine;
  auto* sub = app.add_subcommand("submit", "upload a capture and queue a job");
  sub->add_option("inputs", submit.inputs,
                  "capture folder (NN.png + calibration txt), or photo files")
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
  int iterations = 0, max_iterations = 0, resolution = 0, holdout = 0;
  int refine_iterations = 0;
  uint64_t seed = 0;
  double time_budget = 0;
  sub->add_option("--iterations", iterations, "steps per start (0: adaptive)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--max-iterations", max_iterations, "adaptive cap")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--time-budget", time_budget, "seconds (0: none)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--resolution", resolution, "per-pixel working resolution");
  sub->add_option("--refine", refine, "refinement resolutions, e.g. 512 1024");
  sub->add_option("--refine-iterations", refine_iterations, "per resolution");
  sub->add_option("--holdout", holdout, "leave the last K views out");
  sub->add_option("--seed", seed, "random seed");
  sub->add_option("--frame-size-cm", submit.frame_size_cm,
                  "raw photos: outer extent of the marker ring");
  sub->add_option("--frame-depth-cm", submit.frame_depth_cm,
                  "raw photos: material plane below the markers");
  sub->add_option("--label", submit.label, "free text shown by list");
  sub->add_option("--idempotency-key", submit.idempotency_key,
                  "resubmitting with the same key returns the first job");
  sub->add_flag("--watch", submit.watch, "follow the job until it ends");

  std::string id, dir, state, service;
  int limit = 0;
  bool final_only = false;
  auto* watch = app.add_subcommand("watch", "follow a job's progress");
  watch->add_option("id", id)->required();
  auto* get = app.add_subcommand("get", "show a job");
  get->add_option("id", id)->required();
  auto* list = app.add_subcommand("list", "list your jobs, newest first");
  list->add_option("--state", state, "only jobs in this state");
  list->add_option("--limit", limit, "at most this many");
  auto* cancel = app.add_subcommand("cancel", "cancel a job in any state");
  cancel->add_option("id", id)->required();
  auto* download = app.add_subcommand("download", "fetch a job's results");
  download->add_option("id", id)->required();
  download->add_option("dir", dir, "output folder")->required();
  download->add_flag("--final-only", final_only,
                     "only the final maps and summary.json");
  auto* del = app.add_subcommand("delete", "delete a job and its files");
  del->add_option("id", id)->required();
  auto* purge =
      app.add_subcommand("delete-all", "delete every job of your tenant");
  bool yes = false;
  purge->add_flag("--yes", yes, "confirm")->required();
  auto* health = app.add_subcommand("health", "exit 0 when the server serves");
  auto* info = app.add_subcommand(
      "info", "server version, model, methods and submission limits");
  health->add_option("--service", service, "service name (empty: server)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }

  Connection c(conn);
  if (sub->parsed()) {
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
    o.set_working_resolution(resolution);
    for (int r : refine) o.add_refine_resolutions(r);
    o.set_refine_iterations(refine_iterations);
    o.set_holdout(holdout);
    o.set_seed(seed);
    submit.quiet = quiet;
    return Submit(c, submit, json);
  }
  if (watch->parsed()) return Watch(c, id, json, quiet);
  if (get->parsed()) return Get(c, id, json);
  if (list->parsed()) return List(c, state, limit, json);
  if (cancel->parsed()) return Cancel(c, id, json);
  if (download->parsed()) return Download(c, id, dir, final_only, json, quiet);
  if (del->parsed()) return Delete(c, id);
  if (purge->parsed()) return DeleteTenant(c, json);
  if (health->parsed()) return Health(c, service, json);
  if (info->parsed()) return Info(c, json);
  return kExitUsage;
}
