// One contract, both stores: every JobStore test runs against the embedded
// SQLite file and against a throw-away PostgreSQL (tests/service/
// postgres_server.h), so replicas see what a single server sees.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "server/store/pg_job_store.h"
#include "server/store/sqlite_job_store.h"
#include "server/util/clock.h"
#include "tests/service/harness.h"
#include "tests/service/postgres_server.h"

namespace mg::testing {
namespace {

namespace fs = std::filesystem;
using server::JobQuery;
using server::JobRecord;
using server::JobStore;
using server::NowUnixMs;
using server::StoreQuotas;

JobRecord Record(const std::string& id, const std::string& tenant,
                 pb::JobState state = pb::QUEUED) {
  JobRecord r;
  r.job.set_id(id);
  r.job.set_state(state);
  r.job.set_label("label of " + id);
  r.tenant = tenant;
  r.stored_bytes = 100;
  return r;
}

class JobStoreContract : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    root_ = MakeTempDir("mg-store-");
    if (GetParam() == "sqlite") {
      auto s = server::SqliteJobStore::Open(root_ + "/jobs.db");
      ASSERT_TRUE(s.ok()) << s.status().ToString();
      store_ = std::move(s).value();
    } else {
      MG_REQUIRE_POSTGRES(pg_);
      url_ = pg_->NewDatabase();
      auto s = server::PgJobStore::Open(url_, "replica-a");
      ASSERT_TRUE(s.ok()) << s.status().ToString();
      store_ = std::move(s).value();
    }
  }
  void TearDown() override {
    store_.reset();
    pg_.reset();
    RemoveTree(root_);
  }
  JobRecord Insert(const std::string& id, const std::string& tenant,
                   pb::JobState state = pb::QUEUED) {
    JobRecord r = Record(id, tenant, state);
    EXPECT_TRUE(store_->Insert(&r).ok()) << id;
    return r;
  }

  std::string root_, url_;
  std::unique_ptr<PostgresServer> pg_;
  std::unique_ptr<JobStore> store_;
};

TEST_P(JobStoreContract, InsertAssignsIncreasingSeqAndRefusesTakenIds) {
  JobRecord a = Insert("a", "t1"), b = Insert("b", "t1");
  EXPECT_GT(a.seq, 0);
  EXPECT_GT(b.seq, a.seq);
  JobRecord again = Record("a", "t2");
  EXPECT_EQ(store_->Insert(&again).code(), StatusCode::kAlreadyExists);
}

TEST_P(JobStoreContract, UpdateReplacesTheRecord) {
  Insert("a", "t1");
  auto got = store_->Get("a");
  ASSERT_TRUE(got.ok());
  JobRecord r = std::move(got).value();
  r.job.set_state(pb::CANCELLED);
  r.job.set_finished_unix_ms(1234);
  r.cache_key = "key";
  r.stored_bytes = 777;
  ASSERT_TRUE(store_->Update(r).ok());
  auto after = store_->Get("a");
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(after->job.state(), pb::CANCELLED);
  EXPECT_EQ(after->job.finished_unix_ms(), 1234);
  EXPECT_EQ(after->job.label(), "label of a");
  EXPECT_EQ(after->cache_key, "key");
  EXPECT_EQ(after->stored_bytes, 777);
  EXPECT_EQ(store_->Get("nope").status().code(), StatusCode::kNotFound);
  JobRecord missing = Record("nope", "t1");
  EXPECT_EQ(store_->Update(missing).code(), StatusCode::kNotFound);
}

TEST_P(JobStoreContract, ListFiltersPagesAndOrders) {
  Insert("a", "t1");
  Insert("b", "t2");
  Insert("c", "t1", pb::SUCCEEDED);
  JobRecord d = Insert("d", "t1");
  JobQuery q;
  q.tenant = "t1";
  auto all = store_->List(q);
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 3u);
  EXPECT_EQ((*all)[0].job.id(), "d");  // newest first
  q.states = {pb::QUEUED};
  q.oldest_first = true;
  auto queued = store_->List(q);
  ASSERT_TRUE(queued.ok());
  ASSERT_EQ(queued->size(), 2u);
  EXPECT_EQ((*queued)[0].job.id(), "a");
  JobQuery page;
  page.before_seq = d.seq;
  page.limit = 2;
  auto older = store_->List(page);
  ASSERT_TRUE(older.ok());
  ASSERT_EQ(older->size(), 2u);
  EXPECT_EQ((*older)[0].job.id(), "c");
  EXPECT_EQ((*older)[1].job.id(), "b");
}

TEST_P(JobStoreContract, ListFiltersByLabelAndLastUpdate) {
  JobRecord a = Insert("a", "t1");
  JobRecord b = Insert("b", "t1");
  EXPECT_GT(a.job.updated_unix_ms(), 0);
  JobQuery by_label;
  by_label.label = "label of b";
  auto labelled = store_->List(by_label);
  ASSERT_TRUE(labelled.ok());
  ASSERT_EQ(labelled->size(), 1u);
  EXPECT_EQ((*labelled)[0].job.id(), "b");

  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const int64_t before_update = NowUnixMs();
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  JobRecord changed = store_->Get("a").value();
  changed.job.set_state(pb::CANCELLED);
  ASSERT_TRUE(store_->Update(changed).ok());
  JobQuery recent;
  recent.updated_after_ms = before_update;
  auto updated = store_->List(recent);
  ASSERT_TRUE(updated.ok());
  ASSERT_EQ(updated->size(), 1u);
  EXPECT_EQ((*updated)[0].job.id(), "a");
  EXPECT_GT((*updated)[0].job.updated_unix_ms(), before_update);
}

TEST_P(JobStoreContract, FinishedBeforeSelectsOnlyOldTerminalJobs) {
  JobRecord old = Record("old", "t1", pb::SUCCEEDED);
  old.job.set_finished_unix_ms(1000);
  ASSERT_TRUE(store_->Insert(&old).ok());
  JobRecord fresh = Record("fresh", "t1", pb::FAILED);
  fresh.job.set_finished_unix_ms(5000);
  ASSERT_TRUE(store_->Insert(&fresh).ok());
  Insert("queued", "t1");
  JobQuery q;
  q.finished_before_ms = 2000;
  auto rows = store_->List(q);
  ASSERT_TRUE(rows.ok());
  ASSERT_EQ(rows->size(), 1u);
  EXPECT_EQ((*rows)[0].job.id(), "old");
}

TEST_P(JobStoreContract, CountsBytesAndDelete) {
  Insert("a", "t1");
  Insert("b", "t1", pb::SUCCEEDED);
  Insert("c", "t2");
  auto counts = store_->CountByState("t1");
  ASSERT_TRUE(counts.ok());
  EXPECT_EQ((*counts)[pb::QUEUED], 1);
  EXPECT_EQ((*counts)[pb::SUCCEEDED], 1);
  EXPECT_EQ((*counts)[pb::RUNNING], 0);
  auto everyone = store_->CountByState("");
  ASSERT_TRUE(everyone.ok());
  EXPECT_EQ((*everyone)[pb::QUEUED], 2);
  EXPECT_EQ(store_->StoredBytes("t1").value(), 200);
  ASSERT_TRUE(store_->Delete("a").ok());
  EXPECT_EQ(store_->Get("a").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store_->StoredBytes("t1").value(), 100);
}

TEST_P(JobStoreContract, FindsByIdempotencyKeyAndCacheKeyPerTenant) {
  JobRecord a = Record("a", "t1");
  a.idempotency_key = "k1";
  ASSERT_TRUE(store_->Insert(&a).ok());
  JobRecord hit = Record("hit", "t1", pb::SUCCEEDED);
  hit.cache_key = "c1";
  ASSERT_TRUE(store_->Insert(&hit).ok());
  JobRecord queued = Record("queued", "t1");
  queued.cache_key = "c1";
  ASSERT_TRUE(store_->Insert(&queued).ok());
  auto by_key = store_->FindByIdempotencyKey("t1", "k1");
  ASSERT_TRUE(by_key.ok());
  ASSERT_TRUE(by_key->has_value());
  EXPECT_EQ((*by_key)->job.id(), "a");
  EXPECT_FALSE(store_->FindByIdempotencyKey("t2", "k1")->has_value());
  auto cached = store_->FindSucceeded("t1", "c1");
  ASSERT_TRUE(cached.ok());
  ASSERT_TRUE(cached->has_value());
  EXPECT_EQ((*cached)->job.id(), "hit");
  EXPECT_FALSE(store_->FindSucceeded("t2", "c1")->has_value());
}

TEST_P(JobStoreContract, InsertAdmittedReturnsTheKeysHolderAndKeepsLimits) {
  JobRecord first = Record("first", "t1");
  first.idempotency_key = "k";
  StoreQuotas none;
  auto admitted = store_->InsertAdmitted(&first, none);
  ASSERT_TRUE(admitted.ok()) << admitted.status().ToString();
  EXPECT_FALSE(admitted->has_value());
  JobRecord again = Record("again", "t1");
  again.idempotency_key = "k";
  auto holder = store_->InsertAdmitted(&again, none);
  ASSERT_TRUE(holder.ok());
  ASSERT_TRUE(holder->has_value());
  EXPECT_EQ((*holder)->job.id(), "first");
  EXPECT_EQ(store_->Get("again").status().code(), StatusCode::kNotFound);

  StoreQuotas one_queued;
  one_queued.queue_limit = 1;
  JobRecord second = Record("second", "t2");
  EXPECT_EQ(store_->InsertAdmitted(&second, one_queued).status().code(),
            StatusCode::kResourceExhausted);
  StoreQuotas bytes;
  bytes.tenant_max_bytes = 150;
  JobRecord big = Record("big", "t1", pb::SUCCEEDED);
  EXPECT_EQ(store_->InsertAdmitted(&big, bytes).status().code(),
            StatusCode::kResourceExhausted);
}

TEST_P(JobStoreContract, UpdatesFromAStaleReadOrOverARunAreAborted) {
  Insert("a", "t1");
  JobRecord first = store_->Get("a").value();
  JobRecord second = store_->Get("a").value();
  first.job.set_label("first");
  ASSERT_TRUE(store_->Update(first).ok());
  second.job.set_state(pb::CANCELLED);
  EXPECT_EQ(store_->Update(second).code(), StatusCode::kAborted);
  EXPECT_EQ(store_->Get("a")->job.label(), "first");

  auto claimed = store_->Claim(60'000);
  ASSERT_TRUE(claimed.ok() && claimed->has_value());
  JobRecord stale = store_->Get("a").value();  // RUNNING, read by a bystander
  std::unique_ptr<JobStore> other;
  if (GetParam() == "sqlite") {
    auto s = server::SqliteJobStore::Open(root_ + "/jobs.db", "b");
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    other = std::move(s).value();
  } else {
    auto s = server::PgJobStore::Open(url_, "b");
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    other = std::move(s).value();
  }
  stale.job.set_state(pb::CANCELLED);
  EXPECT_EQ(other->Update(stale).code(), StatusCode::kAborted)
      << "a write over another server's run";
  EXPECT_EQ(store_->Get("a")->job.state(), pb::RUNNING);
}

INSTANTIATE_TEST_SUITE_P(BothStores, JobStoreContract,
                         ::testing::Values("sqlite", "postgresql"));

}  // namespace
}  // namespace mg::testing
