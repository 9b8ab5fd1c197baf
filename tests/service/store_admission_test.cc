// SqliteJobStore::InsertAdmitted: one job per idempotency key and quotas
// that hold however many requests race, and databases from before the
// unique key still open.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <stdlib.h>

#include <atomic>
#include <filesystem>
#include <thread>
#include <vector>

#include "server/store/sqlite_job_store.h"
#include "server/util/error_reason.h"

namespace mg::server {
namespace {

namespace fs = std::filesystem;

std::string TempDir() {
  std::string tmpl = (fs::temp_directory_path() / "mg-store-XXXXXX").string();
  return mkdtemp(tmpl.data());
}

JobRecord Record(const std::string& id, const std::string& tenant,
                 const std::string& key, int64_t bytes = 0) {
  JobRecord r;
  r.job.set_id(id);
  r.job.set_state(pb::QUEUED);
  r.tenant = tenant;
  r.idempotency_key = key;
  r.request_hash = "h:" + key;
  r.stored_bytes = bytes;
  return r;
}

class StoreAdmission : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir();
    auto opened = SqliteJobStore::Open(dir_ + "/jobs.db");
    ASSERT_TRUE(opened.ok()) << opened.status().ToString();
    store_ = std::move(opened).value();
  }
  void TearDown() override {
    store_.reset();
    fs::remove_all(dir_);
  }
  // `n` threads insert at once; returns how many committed, and counts the
  // ones that got the key's holder and the refusals.
  int Race(int n, const std::string& key, const StoreQuotas& limits,
           int* holders, int* refused) {
    std::atomic<int> committed{0}, held{0}, exhausted{0};
    std::atomic<bool> go{false};
    std::vector<std::thread> threads;
    for (int i = 0; i < n; ++i) {
      threads.emplace_back([&, i] {
        while (!go) std::this_thread::yield();
        JobRecord r = Record("job" + std::to_string(i), "alice", key);
        auto got = store_->InsertAdmitted(&r, limits);
        if (!got.ok()) {
          if (got.status().code() == StatusCode::kResourceExhausted) {
            ++exhausted;
          }
        } else if (got->has_value()) {
          ++held;
        } else {
          ++committed;
        }
      });
    }
    go = true;
    for (auto& t : threads) t.join();
    *holders = held;
    *refused = exhausted;
    return committed;
  }

  std::string dir_;
  std::unique_ptr<SqliteJobStore> store_;
};

TEST_F(StoreAdmission, OneJobPerKeyUnderRaces) {
  int holders = 0, refused = 0;
  EXPECT_EQ(Race(6, "k1", {}, &holders, &refused), 1);
  EXPECT_EQ(holders, 5);
  EXPECT_EQ(refused, 0);
  auto found = store_->FindByIdempotencyKey("alice", "k1");
  ASSERT_TRUE(found.ok() && found->has_value());
  EXPECT_EQ((*found)->request_hash, "h:k1");
  // Another tenant's key space is its own; empty keys never collide.
  JobRecord bob = Record("bob1", "bob", "k1");
  auto bobs = store_->InsertAdmitted(&bob, {});
  ASSERT_TRUE(bobs.ok());
  EXPECT_FALSE(bobs->has_value());
  JobRecord e1 = Record("e1", "alice", ""), e2 = Record("e2", "alice", "");
  EXPECT_FALSE(store_->InsertAdmitted(&e1, {})->has_value());
  EXPECT_FALSE(store_->InsertAdmitted(&e2, {})->has_value());
}

TEST_F(StoreAdmission, QuotasHoldUnderRaces) {
  StoreQuotas limits;
  limits.tenant_max_active = 3;
  int holders = 0, refused = 0;
  EXPECT_EQ(Race(10, "", limits, &holders, &refused), 3);
  EXPECT_EQ(refused, 7);
  auto counts = store_->CountByState("alice");
  ASSERT_TRUE(counts.ok());
  EXPECT_EQ((*counts)[pb::QUEUED], 3);

  StoreQuotas bytes;
  bytes.tenant_max_bytes = 100;
  JobRecord big = Record("big", "carol", "", 101);
  EXPECT_EQ(DetailOf(store_->InsertAdmitted(&big, bytes).status()).reason,
            Reason::kTenantStorageQuota);
  JobRecord fits = Record("fits", "carol", "", 100);
  EXPECT_TRUE(store_->InsertAdmitted(&fits, bytes).ok());

  StoreQuotas queue;
  queue.queue_limit = 4;  // alice's 3 + carol's 1 already wait
  JobRecord more = Record("more", "dave", "");
  const Status full = store_->InsertAdmitted(&more, queue).status();
  EXPECT_EQ(full.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(DetailOf(full).reason, Reason::kQueueFull);
  more.job.set_state(pb::SUCCEEDED);  // a cache hit does not queue
  EXPECT_TRUE(store_->InsertAdmitted(&more, queue).ok());
}

TEST(StoreMigration, DatabaseWithDuplicateKeysStillOpens) {
  const std::string dir = TempDir();
  const std::string path = dir + "/jobs.db";
  {
    // The schema before unique keys and request hashes, with duplicates.
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    const char* sql = R"sql(
CREATE TABLE jobs (
  seq INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT NOT NULL UNIQUE,
  tenant TEXT NOT NULL, state INTEGER NOT NULL,
  finished_ms INTEGER NOT NULL DEFAULT 0,
  idempotency_key TEXT NOT NULL DEFAULT '',
  cache_key TEXT NOT NULL DEFAULT '',
  stored_bytes INTEGER NOT NULL DEFAULT 0,
  job BLOB NOT NULL, raw_photos BLOB NOT NULL);
CREATE INDEX jobs_idem ON jobs (tenant, idempotency_key);
INSERT INTO jobs (id, tenant, state, idempotency_key, job, raw_photos)
  VALUES ('a', 't', 1, 'dup', x'', x''), ('b', 't', 1, 'dup', x'', x''),
         ('c', 't', 1, 'dup', x'', x''), ('d', 't', 1, '', x'', x'');
)sql";
    ASSERT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  auto opened = SqliteJobStore::Open(path);
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  auto store = std::move(opened).value();
  JobQuery all;
  auto rows = store->List(all);
  ASSERT_TRUE(rows.ok());
  EXPECT_EQ(rows->size(), 4u);  // every job kept
  auto holder = store->FindByIdempotencyKey("t", "dup");
  ASSERT_TRUE(holder.ok() && holder->has_value());
  EXPECT_EQ((*holder)->seq, 1);  // the first job keeps the key
  JobRecord again = Record("e", "t", "dup");
  auto got = store->InsertAdmitted(&again, {});
  ASSERT_TRUE(got.ok());
  ASSERT_TRUE(got->has_value());
  EXPECT_EQ((*got)->seq, 1);
  // Reopening a migrated database changes nothing.
  store.reset();
  EXPECT_TRUE(SqliteJobStore::Open(path).ok());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mg::server
