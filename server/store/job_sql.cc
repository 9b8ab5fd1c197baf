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

std::string FairShareNextSql(const std::function<std::string(int)>& placeholder,
                             int queued, int running) {
  return "SELECT q.seq FROM (SELECT tenant, MIN(seq) AS seq FROM jobs WHERE "
         "state = " +
         placeholder(queued) +
         " GROUP BY tenant) AS q LEFT JOIN (SELECT tenant, COUNT(*) AS n FROM "
         "jobs WHERE state = " +
         placeholder(running) +
         " GROUP BY tenant) AS r ON r.tenant = q.tenant LEFT JOIN "
         "tenant_shares AS t ON t.tenant = q.tenant ORDER BY COALESCE(r.n, 0), "
         "COALESCE(t.last_served, 0), q.seq LIMIT 1";
}

std::string MarkServedSql(const std::function<std::string(int)>& placeholder,
                          int tenant) {
  return "INSERT INTO tenant_shares (tenant, last_served) VALUES (" +
         placeholder(tenant) +
         ", (SELECT COALESCE(MAX(last_served), 0) + 1 FROM tenant_shares)) ON "
         "CONFLICT (tenant) DO UPDATE SET last_served = excluded.last_served";
}

void MarkClaimed(JobRecord* r, const std::string& replica, int64_t now_ms) {
  r->job.set_state(pb::RUNNING);
  r->job.set_replica(replica);
  r->job.set_attempts(r->job.attempts() + 1);
  r->job.set_started_unix_ms(now_ms);
  r->job.set_updated_unix_ms(now_ms);
}

void Requeue(JobRecord* r, const JobStore::CrashVerdict& quarantine) {
  r->job.clear_replica();
  if (!quarantine(r)) r->job.set_state(pb::QUEUED);
}

Status ReadEvent(const std::string& id, int64_t seq, const std::string& bytes,
                 pb::JobEvent* e) {
  if (!e->ParseFromString(bytes)) {
    return DataLossError("job store: unreadable event " + std::to_string(seq) +
                         " of job " + id);
  }
  e->set_seq(seq);
  return OkStatus();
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
