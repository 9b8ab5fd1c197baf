// A few PostgreSQL connections shared by one store's calls: a call takes a
// connection for its statement or transaction and gives it back, so that
// the calls of several workers and requests run side by side instead of
// queueing behind one connection.
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/engine/status.h"
#include "server/store/pg_connection.h"

namespace mg::server {

class PgPool {
 public:
  // `size` connections to `url`, opened now (PgConnection::Open's errors).
  static StatusOr<std::unique_ptr<PgPool>> Open(const std::string& url,
                                                int size);

  // One connection, the holder's alone until the lease is destroyed.
  class Lease {
   public:
    Lease(Lease&& other) noexcept;
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    Lease& operator=(Lease&&) = delete;
    ~Lease();
    PgConnection* operator->() const { return conn_; }
    PgConnection* get() const { return conn_; }

   private:
    friend class PgPool;
    Lease(PgPool* pool, PgConnection* conn) : pool_(pool), conn_(conn) {}
    PgPool* pool_;
    PgConnection* conn_;
  };
  // Waits until a connection is free. A call takes one lease at a time, so
  // that callers never wait on each other in a cycle.
  Lease Acquire();
  int size() const { return static_cast<int>(all_.size()); }

 private:
  PgPool() = default;
  void Return(PgConnection* conn);

  std::vector<std::unique_ptr<PgConnection>> all_;
  std::mutex mu_;
  std::condition_variable freed_;
  std::vector<PgConnection*> free_;
};

}  // namespace mg::server
