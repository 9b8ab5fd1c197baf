// mgclient's commands; each returns the process exit code (exit_codes.h).
#pragma once

#include <string>
#include <vector>

#include "client/connection.h"
#include "materialgan/v1/materialgan.pb.h"

namespace mg::client {

namespace pb = ::materialgan::v1;

struct SubmitArgs {
  std::vector<std::string> inputs;  // one capture folder, or files
  pb::JobOptions options;
  double frame_size_cm = 0;  // > 0: raw photos of the tag frame
  double frame_depth_cm = 0;
  std::string label, idempotency_key;
  bool watch = false;
  bool quiet = false;  // no upload or watch progress on stderr
};

int Submit(const Connection& c, const SubmitArgs& args, bool json);
int Watch(const Connection& c, const std::string& id, bool json, bool quiet);
int Get(const Connection& c, const std::string& id, bool json);
struct ListArgs {
  std::string state;  // only jobs in this state ("" all)
  std::string label;  // only jobs with exactly this label ("" all)
  int limit = 0;      // at most this many (0 all)
};

int List(const Connection& c, const ListArgs& args, bool json);
int Cancel(const Connection& c, const std::string& id, bool json);
int Download(const Connection& c, const std::string& id, const std::string& dir,
             bool final_only, bool json, bool quiet);
int Delete(const Connection& c, const std::string& id, bool json);
int DeleteTenant(const Connection& c, bool json);
int Health(const Connection& c, const std::string& service, bool json);

}  // namespace mg::client
