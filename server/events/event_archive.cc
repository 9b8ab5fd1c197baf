#include "server/events/event_archive.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "server/util/files.h"
#include "server/util/job_paths.h"

namespace mg::server {

namespace {
// A record larger than this is damage, not an event.
constexpr uint32_t kMaxEventBytes = 16 << 20;
}  // namespace

std::string EventArchive::PathFor(const std::string& job_id) const {
  return PathsFor(data_dir_, job_id).dir + "/events";
}

Status EventArchive::Write(const std::string& job_id,
                           const std::vector<pb::JobEvent>& events) const {
  const std::string path = PathFor(job_id);
  if (!std::filesystem::is_directory(PathsFor(data_dir_, job_id).dir)) {
    return NotFoundError("job folder of " + job_id + " is gone");
  }
  std::string bytes;
  {
    google::protobuf::io::StringOutputStream raw(&bytes);
    google::protobuf::io::CodedOutputStream out(&raw);
    for (const pb::JobEvent& e : events) {
      out.WriteVarint32(static_cast<uint32_t>(e.ByteSizeLong()));
      e.SerializeWithCachedSizes(&out);
    }
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream file(tmp, std::ios::binary | std::ios::trunc);
    file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!file.flush()) return InternalError("cannot write " + tmp);
  }
  MG_RETURN_IF_ERROR(SyncPath(tmp));
  return DurableRename(tmp, path);
}

std::optional<std::vector<pb::JobEvent>> EventArchive::Read(
    const std::string& job_id) const {
  std::ifstream file(PathFor(job_id), std::ios::binary);
  if (!file) return std::nullopt;
  std::stringstream buffer;
  buffer << file.rdbuf();
  const std::string bytes = buffer.str();
  google::protobuf::io::ArrayInputStream raw(bytes.data(),
                                             static_cast<int>(bytes.size()));
  google::protobuf::io::CodedInputStream in(&raw);
  std::vector<pb::JobEvent> events;
  uint32_t size = 0;
  const int end = static_cast<int>(bytes.size());
  while (in.CurrentPosition() < end) {
    // A length cut short (a torn tail) fails here, wherever it stops.
    if (!in.ReadVarint32(&size)) return std::nullopt;
    if (size > kMaxEventBytes) return std::nullopt;
    const auto limit = in.PushLimit(static_cast<int>(size));
    pb::JobEvent e;
    if (!e.ParseFromCodedStream(&in) || !in.ConsumedEntireMessage()) {
      return std::nullopt;
    }
    in.PopLimit(limit);
    events.push_back(std::move(e));
  }
  // A torn or damaged tail: no history rather than part of one.
  if (in.CurrentPosition() != static_cast<int>(bytes.size())) {
    return std::nullopt;
  }
  return events;
}

}  // namespace mg::server
