// A jobs.db written before numbered migrations (no schema_version table,
// the first columns only, duplicate idempotency keys) opens in place: its
// jobs are kept and the queue and event log work on it.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>

#include "server/store/sqlite_job_store.h"
#include "tests/service/harness.h"

namespace mg::testing {
namespace {

// The schema of the first mgserver releases, before request_hash, label,
// updated_ms and the unique key index.
constexpr char kUnversionedSchema[] = R"sql(
CREATE TABLE jobs (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  id TEXT NOT NULL UNIQUE,
  tenant TEXT NOT NULL,
  state INTEGER NOT NULL,
  finished_ms INTEGER NOT NULL DEFAULT 0,
  idempotency_key TEXT NOT NULL DEFAULT '',
  cache_key TEXT NOT NULL DEFAULT '',
  stored_bytes INTEGER NOT NULL DEFAULT 0,
  job BLOB NOT NULL,
  raw_photos BLOB NOT NULL
);
CREATE INDEX jobs_idem ON jobs (tenant, idempotency_key);
)sql";

void InsertOld(sqlite3* db, const std::string& id, pb::JobState state,
               const std::string& key) {
  pb::Job job;
  job.set_id(id);
  job.set_state(state);
  job.set_attempts(2);
  const std::string blob = job.SerializeAsString();
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db,
                               "INSERT INTO jobs (id, tenant, state, "
                               "idempotency_key, job, raw_photos) VALUES (?1, "
                               "'t', ?2, ?3, ?4, x'')",
                               -1, &st, nullptr),
            SQLITE_OK);
  sqlite3_bind_text(st, 1, id.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int(st, 2, state);
  sqlite3_bind_text(st, 3, key.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_blob(st, 4, blob.data(), static_cast<int>(blob.size()),
                    SQLITE_TRANSIENT);
  EXPECT_EQ(sqlite3_step(st), SQLITE_DONE) << sqlite3_errmsg(db);
  sqlite3_finalize(st);
}

int64_t SchemaVersion(const std::string& path) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  int64_t version = -1;
  if (sqlite3_prepare_v2(db, "SELECT version FROM schema_version", -1, &st,
                         nullptr) == SQLITE_OK &&
      sqlite3_step(st) == SQLITE_ROW) {
    version = sqlite3_column_int64(st, 0);
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return version;
}

class SqliteMigration : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = MakeTempDir("mg-migrate-");
    path_ = root_ + "/jobs.db";
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, kUnversionedSchema, nullptr, nullptr, nullptr),
              SQLITE_OK);
    InsertOld(db, "done", pb::SUCCEEDED, "k");
    InsertOld(db, "waiting", pb::QUEUED, "k");  // the key's second holder
    InsertOld(db, "interrupted", pb::RUNNING, "");
    sqlite3_close(db);
  }
  void TearDown() override { RemoveTree(root_); }

  std::string root_, path_;
};

TEST_F(SqliteMigration, AnUnversionedFileKeepsItsJobsAndGainsTheQueue) {
  auto opened = server::SqliteJobStore::Open(path_);
  ASSERT_TRUE(opened.ok()) << opened.status().ToString();
  std::unique_ptr<server::SqliteJobStore> store = std::move(opened).value();
  EXPECT_EQ(SchemaVersion(path_), 3);

  auto done = store->Get("done");
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  EXPECT_EQ(done->job.state(), pb::SUCCEEDED);
  EXPECT_EQ(done->idempotency_key, "k");
  EXPECT_EQ(store->Get("waiting")->idempotency_key, "")
      << "the later holder of a duplicate key keeps the job, not the key";

  // The interrupted run belonged to the dead server: registering takes it
  // back; then the queue serves both pending jobs in submission order.
  ASSERT_TRUE(store->RegisterReplica(30'000).ok());
  auto requeued =
      store->RequeueExpired([](server::JobRecord*) { return false; });
  ASSERT_TRUE(requeued.ok()) << requeued.status().ToString();
  ASSERT_EQ(requeued->size(), 1u);
  EXPECT_EQ((*requeued)[0].job.id(), "interrupted");
  auto first = store->Claim(30'000);
  ASSERT_TRUE(first.ok() && first->has_value()) << first.status().ToString();
  EXPECT_EQ((*first)->job.id(), "waiting");
  EXPECT_EQ((*first)->job.attempts(), 3) << "attempts continue from the blob";
  auto second = store->Claim(30'000);
  ASSERT_TRUE(second.ok() && second->has_value());
  EXPECT_EQ((*second)->job.id(), "interrupted");

  pb::JobEvent e;
  e.set_kind(pb::STATE);
  e.set_state(pb::RUNNING);
  ASSERT_TRUE(store->AppendEvents({{"waiting", e}}).ok());
  EXPECT_EQ(store->Events("waiting", 0, 10)->size(), 1u);

  // Reopening finds the current version and changes nothing.
  store.reset();
  auto again = server::SqliteJobStore::Open(path_);
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ((*again)->Get("waiting")->job.state(), pb::RUNNING);
  EXPECT_EQ(SchemaVersion(path_), 3);
}

TEST_F(SqliteMigration, ANewerSchemaIsRefusedNamingBothVersions) {
  ASSERT_TRUE(server::SqliteJobStore::Open(path_).ok());
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "UPDATE schema_version SET version = 99", nullptr,
                         nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  auto refused = server::SqliteJobStore::Open(path_);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("99"), std::string::npos)
      << refused.status().message();
  EXPECT_NE(refused.status().message().find(path_), std::string::npos)
      << refused.status().message();
}

}  // namespace
}  // namespace mg::testing
