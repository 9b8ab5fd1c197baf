// The event history of finished jobs, on disk instead of in memory: when a
// job's stream ends, EventHub hands its history here (every event but
// PROGRESS, which is bulky and says nothing once the job is over) and drops
// it from memory; late watchers replay it from DATA/jobs/<id>/events.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/engine/status.h"
#include "materialgan/v1/materialgan.pb.h"

namespace mg::server {

namespace pb = ::materialgan::v1;

class EventArchive {
 public:
  explicit EventArchive(std::string data_dir)
      : data_dir_(std::move(data_dir)) {}

  // Durable (fsynced) before the hub forgets the stream.
  Status Write(const std::string& job_id,
               const std::vector<pb::JobEvent>& events) const;
  // Empty when the job has no archive (it finished before archives existed,
  // or its folder is gone).
  std::optional<std::vector<pb::JobEvent>> Read(
      const std::string& job_id) const;

 private:
  std::string PathFor(const std::string& job_id) const;
  std::string data_dir_;
};

}  // namespace mg::server
