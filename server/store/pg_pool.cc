#include "server/store/pg_pool.h"

#include <utility>

namespace mg::server {

StatusOr<std::unique_ptr<PgPool>> PgPool::Open(const std::string& url,
                                               int size) {
  std::unique_ptr<PgPool> pool(new PgPool());
  for (int i = 0; i < size; ++i) {
    MG_ASSIGN_OR_RETURN(std::unique_ptr<PgConnection> conn,
                        PgConnection::Open(url));
    pool->free_.push_back(conn.get());
    pool->all_.push_back(std::move(conn));
  }
  return pool;
}

PgPool::Lease::Lease(Lease&& other) noexcept
    : pool_(other.pool_), conn_(std::exchange(other.conn_, nullptr)) {}

PgPool::Lease::~Lease() {
  if (conn_ != nullptr) pool_->Return(conn_);
}

PgPool::Lease PgPool::Acquire() {
  std::unique_lock<std::mutex> lock(mu_);
  freed_.wait(lock, [this] { return !free_.empty(); });
  PgConnection* conn = free_.back();
  free_.pop_back();
  return Lease(this, conn);
}

void PgPool::Return(PgConnection* conn) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    free_.push_back(conn);
  }
  freed_.notify_one();
}

}  // namespace mg::server
