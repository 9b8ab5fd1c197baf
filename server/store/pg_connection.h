// One libpq connection with parameterised statements, transactions and a
// reconnect after the database went away (restart, failover).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/engine/status.h"

struct pg_conn;
struct pg_result;

namespace mg::server {

// A statement parameter: text, or bytes sent as binary (bytea).
struct PgParam {
  std::string value;
  bool binary = false;
  static PgParam Bytes(std::string v) { return {std::move(v), true}; }
};
PgParam PgInt(int64_t v);

// The rows of a statement, text-format columns.
class PgRows {
 public:
  explicit PgRows(pg_result* result);
  ~PgRows();
  PgRows(PgRows&& other) noexcept;
  PgRows(const PgRows&) = delete;
  PgRows& operator=(const PgRows&) = delete;

  int size() const;
  int64_t affected() const;  // rows an INSERT/UPDATE/DELETE changed
  std::string Text(int row, int col) const;
  int64_t Int(int row, int col) const;
  bool Bool(int row, int col) const;
  std::string Bytes(int row, int col) const;  // a bytea column

 private:
  friend class PgConnection;
  pg_result* result_;
};

class PgConnection {
 public:
  // Connects to `url` (postgresql://...); UNAVAILABLE names the server.
  static StatusOr<std::unique_ptr<PgConnection>> Open(const std::string& url);
  ~PgConnection();

  // Runs one statement ($1, $2, ... bind `params`). A statement outside a
  // transaction is retried once on a fresh connection when the old one
  // broke. ALREADY_EXISTS on a unique violation, UNAVAILABLE when the
  // database cannot be reached.
  StatusOr<PgRows> Exec(const std::string& sql,
                        const std::vector<PgParam>& params = {});
  Status Begin();
  Status Commit();
  void Rollback();  // best effort: a broken connection has none to undo

  // LISTEN support: the socket to wait on and notifications received.
  int socket() const;
  // Reads input; returns the number of notifications consumed.
  StatusOr<int> ConsumeNotifications();
  Status Reconnect();

 private:
  PgConnection(std::string url, pg_conn* conn)
      : url_(std::move(url)), conn_(conn) {}
  StatusOr<PgRows> ExecOnce(const std::string& sql,
                            const std::vector<PgParam>& params);
  bool broken() const;

  std::string url_;
  pg_conn* conn_;
  bool in_transaction_ = false;
};

// The url without its password, for logs and errors.
std::string RedactedUrl(const std::string& url);

}  // namespace mg::server
