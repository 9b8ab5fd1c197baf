#include "server/store/job_sql.h"

#include <limits>

namespace mg::server {

Status ReadRecord(const RecordRow& row, JobRecord* r) {
  r->seq = row.integer(0);
  r->tenant = row.text(1);
  r->idempotency_key = row.text(2);
  r->cache_key = row.text(3);
  r->stored_bytes = row.integer(4);
  r->request_hash = row.text(7);
  r->version = row.integer(8);
  if (!r->job.ParseFromString(row.blob(5)) ||
      !r->raw_photos.ParseFromString(row.blob(6))) {
    return DataLossError("job store: unreadable record at seq " +
                         std::to_string(r->seq));
  }
  return OkStatus();
}

std::optional<JobRecord> FirstOf(std::vector<JobRecord> rows) {
  if (rows.empty()) return std::nullopt;
  return std::move(rows.front());
}

std::map<std::string, std::vector<pb::JobEvent>> EventsByJob(
    const std::vector<std::pair<std::string, pb::JobEvent>>& events) {
  std::map<std::string, std::vector<pb::JobEvent>> by_job;
  for (const auto& [id, e] : events) by_job[id].push_back(e);
  return by_job;
}

bool HoldsAnyAttempt(const HeldLeases& held, const std::string& id) {
  auto it = held.lower_bound({id, std::numeric_limits<int>::min()});
  return it != held.end() && it->first == id;
}

void ForgetJob(HeldLeases* held, const std::string& id) {
  while (HoldsAnyAttempt(*held, id)) {
    held->erase(held->lower_bound({id, std::numeric_limits<int>::min()}));
  }
}

SqlStatement UpdateCondition(
    const JobRecord& r, bool run, const std::string& replica, int first,
    const std::function<std::string(int)>& placeholder) {
  SqlStatement st;
  auto bind = [&](SqlArg value) {
    st.args.push_back(std::move(value));
    return placeholder(first + static_cast<int>(st.args.size()) - 1);
  };
  const int64_t running = static_cast<int64_t>(pb::RUNNING);
  if (run) {
    st.sql = "state = " + bind(running) + " AND replica = " + bind(replica) +
             " AND attempts = " + bind(int64_t{r.job.attempts()});
  } else {
    st.sql = "state <> " + bind(running) + " AND version = " + bind(r.version);
  }
  return st;
}

Status UpdateRefused(const JobRecord& r, bool exists, bool run,
                     const std::string& holder, int64_t holder_attempt) {
  const std::string& id = r.job.id();
  if (!exists) return NotFoundError("job " + id + " not found");
  if (run || r.job.state() == pb::RUNNING) {
    return AbortedError("job " + id + ": this replica's lease on attempt " +
                        std::to_string(r.job.attempts()) + " is gone (now " +
                        (holder.empty() ? std::string("unleased")
                                        : "held by " + holder + ", attempt " +
                                              std::to_string(holder_attempt)) +
                        ")");
  }
  return AbortedError("job " + id +
                      " changed since it was read (a worker claimed it, or "
                      "another request changed it); read it again");
}

SqlStatement ListStatement(const JobQuery& q,
                           const std::function<std::string(int)>& placeholder) {
  SqlStatement st;
  st.sql = std::string("SELECT ") + kRecordColumns + " FROM jobs WHERE 1 = 1";
  // Binds `value` (an integer or a string) and returns its placeholder.
  auto bind = [&](auto value) {
    st.args.emplace_back(std::move(value));
    return placeholder(static_cast<int>(st.args.size()));
  };
  if (!q.tenant.empty()) st.sql += " AND tenant = " + bind(q.tenant);
  if (!q.states.empty()) {
    st.sql += " AND state IN (";
    for (size_t i = 0; i < q.states.size(); ++i) {
      st.sql += (i ? ", " : "") + bind(static_cast<int64_t>(q.states[i]));
    }
    st.sql += ")";
  }
  if (q.before_seq > 0) st.sql += " AND seq < " + bind(q.before_seq);
  if (q.finished_before_ms > 0) {
    st.sql +=
        " AND finished_ms > 0 AND finished_ms < " + bind(q.finished_before_ms);
  }
  if (!q.label.empty()) st.sql += " AND label = " + bind(q.label);
  if (q.updated_after_ms > 0) {
    st.sql += " AND updated_ms > " + bind(q.updated_after_ms);
  }
  st.sql += q.oldest_first ? " ORDER BY seq ASC" : " ORDER BY seq DESC";
  if (q.limit > 0) st.sql += " LIMIT " + std::to_string(q.limit);
  return st;
}

}  // namespace mg::server
