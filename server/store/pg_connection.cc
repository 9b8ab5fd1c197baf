#include "server/store/pg_connection.h"

#include <libpq-fe.h>

#include <cstring>

namespace mg::server {

namespace {

// SQLSTATE of a unique-constraint violation.
constexpr char kUniqueViolation[] = "23505";

std::string ConnectionError(pg_conn* conn) {
  std::string msg = conn ? PQerrorMessage(conn) : "out of memory";
  while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) {
    msg.pop_back();
  }
  return msg;
}

}  // namespace

PgParam PgInt(int64_t v) { return {std::to_string(v), false}; }

std::string RedactedUrl(const std::string& url) {
  // postgresql://user:password@host -> postgresql://user:***@host
  size_t scheme = url.find("://");
  size_t at = url.find('@');
  if (scheme == std::string::npos || at == std::string::npos) return url;
  size_t colon = url.find(':', scheme + 3);
  if (colon == std::string::npos || colon > at) return url;
  return url.substr(0, colon + 1) + "***" + url.substr(at);
}

PgRows::PgRows(pg_result* result) : result_(result) {}
PgRows::~PgRows() { PQclear(result_); }
PgRows::PgRows(PgRows&& other) noexcept : result_(other.result_) {
  other.result_ = nullptr;
}
int PgRows::size() const { return PQntuples(result_); }
int64_t PgRows::affected() const {
  const char* n = PQcmdTuples(result_);
  return n && *n ? std::stoll(n) : 0;
}
std::string PgRows::Text(int row, int col) const {
  return std::string(PQgetvalue(result_, row, col),
                     PQgetlength(result_, row, col));
}
int64_t PgRows::Int(int row, int col) const {
  return PQgetisnull(result_, row, col)
             ? 0
             : std::stoll(PQgetvalue(result_, row, col));
}
bool PgRows::Bool(int row, int col) const {
  return PQgetvalue(result_, row, col)[0] == 't';
}
std::string PgRows::Bytes(int row, int col) const {
  size_t n = 0;
  unsigned char* raw = PQunescapeBytea(
      reinterpret_cast<const unsigned char*>(PQgetvalue(result_, row, col)),
      &n);
  if (raw == nullptr) return "";
  std::string out(reinterpret_cast<char*>(raw), n);
  PQfreemem(raw);
  return out;
}

StatusOr<std::unique_ptr<PgConnection>> PgConnection::Open(
    const std::string& url) {
  // Bounds on a database that goes silent, so a call fails instead of
  // hanging (readiness and the lease keeper then see it): connecting, idle
  // TCP probes, unacknowledged writes and one statement. Keywords before
  // `dbname` are defaults: what the URL itself sets wins.
  const char* keys[] = {"connect_timeout",
                        "keepalives",
                        "keepalives_idle",
                        "keepalives_interval",
                        "keepalives_count",
                        "tcp_user_timeout",
                        "options",
                        "dbname",
                        nullptr};
  const char* values[] = {"10",
                          "1",
                          "30",
                          "10",
                          "3",
                          "30000",
                          "-c statement_timeout=30000",
                          url.c_str(),
                          nullptr};
  pg_conn* conn = PQconnectdbParams(keys, values, /*expand_dbname=*/1);
  if (PQstatus(conn) != CONNECTION_OK) {
    std::string msg = ConnectionError(conn);
    PQfinish(conn);
    return Status(StatusCode::kUnavailable, "cannot connect to job store " +
                                                RedactedUrl(url) + ": " + msg);
  }
  auto c = std::unique_ptr<PgConnection>(new PgConnection(url, conn));
  // Notices (e.g. "relation already exists, skipping") are not errors.
  PQsetNoticeProcessor(
      conn, [](void*, const char*) {}, nullptr);
  return c;
}

PgConnection::~PgConnection() { PQfinish(conn_); }

bool PgConnection::broken() const { return PQstatus(conn_) != CONNECTION_OK; }

Status PgConnection::Reconnect() {
  PQreset(conn_);
  if (broken()) {
    return Status(StatusCode::kUnavailable,
                  "job store " + RedactedUrl(url_) +
                      " unreachable: " + ConnectionError(conn_));
  }
  in_transaction_ = false;
  return OkStatus();
}

StatusOr<PgRows> PgConnection::ExecOnce(const std::string& sql,
                                        const std::vector<PgParam>& params) {
  std::vector<const char*> values;
  std::vector<int> lengths, formats;
  for (const PgParam& p : params) {
    values.push_back(p.value.data());
    lengths.push_back(static_cast<int>(p.value.size()));
    formats.push_back(p.binary ? 1 : 0);
  }
  // Without parameters, PQexec also runs scripts (the schema migrations).
  PgRows rows(params.empty() ? PQexec(conn_, sql.c_str())
                             : PQexecParams(conn_, sql.c_str(),
                                            static_cast<int>(params.size()),
                                            nullptr, values.data(),
                                            lengths.data(), formats.data(), 0));
  pg_result* r = rows.result_;
  ExecStatusType st = PQresultStatus(r);
  if (st == PGRES_COMMAND_OK || st == PGRES_TUPLES_OK) return rows;
  if (broken()) {
    return Status(StatusCode::kUnavailable,
                  "job store " + RedactedUrl(url_) +
                      " unreachable: " + ConnectionError(conn_));
  }
  std::string msg = ConnectionError(conn_);
  const char* state = PQresultErrorField(r, PG_DIAG_SQLSTATE);
  if (state && std::strcmp(state, kUniqueViolation) == 0) {
    return Status(StatusCode::kAlreadyExists, "job store: " + msg);
  }
  return InternalError("job store: " + msg);
}

StatusOr<PgRows> PgConnection::Exec(const std::string& sql,
                                    const std::vector<PgParam>& params) {
  if (broken() && !in_transaction_) MG_RETURN_IF_ERROR(Reconnect());
  auto rows = ExecOnce(sql, params);
  if (rows.ok() || rows.status().code() != StatusCode::kUnavailable ||
      in_transaction_) {
    return rows;
  }
  MG_RETURN_IF_ERROR(Reconnect());
  return ExecOnce(sql, params);
}

Status PgConnection::Begin() {
  MG_RETURN_IF_ERROR(Exec("BEGIN").status());
  in_transaction_ = true;
  return OkStatus();
}

Status PgConnection::Commit() {
  Status s = Exec("COMMIT").status();
  in_transaction_ = false;
  return s;
}

void PgConnection::Rollback() {
  if (!broken()) (void)ExecOnce("ROLLBACK", {});
  in_transaction_ = false;
}

int PgConnection::socket() const { return PQsocket(conn_); }

StatusOr<int> PgConnection::ConsumeNotifications() {
  if (PQconsumeInput(conn_) == 0 || broken()) {
    return Status(StatusCode::kUnavailable,
                  "job store notifications: " + ConnectionError(conn_));
  }
  int n = 0;
  while (PGnotify* note = PQnotifies(conn_)) {
    PQfreemem(note);
    ++n;
  }
  return n;
}

}  // namespace mg::server
