// Durable job metadata behind an interface: the embedded SQLite store is the
// default; a shared database can implement the same calls for replicas.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/engine/status.h"
#include "materialgan/v1/materialgan.pb.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

struct JobRecord {
  pb::Job job;  // id, state, options, times, summary: what clients see
  std::string tenant;
  pb::RawPhotos raw_photos;  // meaningful when job.raw_photos()
  std::string idempotency_key;
  std::string cache_key;     // hash of tenant, options and input bytes
  int64_t stored_bytes = 0;  // input + output on disk
  int64_t seq = 0;           // submission order, assigned by Insert
};

struct JobQuery {
  std::string tenant;                // empty: every tenant
  std::vector<pb::JobState> states;  // empty: every state
  int64_t before_seq = 0;            // > 0: only older jobs (paging)
  int64_t finished_before_ms = 0;    // > 0: terminal jobs finished before
  int limit = 0;                     // 0: no limit
  bool oldest_first = false;
};

class JobStore {
 public:
  virtual ~JobStore() = default;
  // Assigns record->seq. ALREADY_EXISTS when the id is taken.
  virtual Status Insert(JobRecord* record) = 0;
  // Replaces the stored record with the same id (NOT_FOUND if absent).
  virtual Status Update(const JobRecord& record) = 0;
  virtual StatusOr<JobRecord> Get(const std::string& id) = 0;
  virtual StatusOr<std::vector<JobRecord>> List(const JobQuery& query) = 0;
  virtual Status Delete(const std::string& id) = 0;
  virtual StatusOr<std::map<pb::JobState, int64_t>> CountByState(
      const std::string& tenant) = 0;  // empty tenant: all
  virtual StatusOr<int64_t> StoredBytes(const std::string& tenant) = 0;
  virtual StatusOr<std::optional<JobRecord>> FindByIdempotencyKey(
      const std::string& tenant, const std::string& key) = 0;
  // A SUCCEEDED job of `tenant` with this cache key, if any.
  virtual StatusOr<std::optional<JobRecord>> FindSucceeded(
      const std::string& tenant, const std::string& cache_key) = 0;
};

}  // namespace mg::server
