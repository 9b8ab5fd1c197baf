#include "client/upload.h"

#include <memory>
#include <streambuf>

namespace mg::client {

namespace {

// Reads a string in place, so uploads from memory copy only into chunks.
// The buffer base comes first: it exists before the stream refers to it.
class StringStream : private std::streambuf, public std::istream {
 public:
  explicit StringStream(const std::string& s) : std::istream(this) {
    char* p = const_cast<char*>(s.data());  // a get area: never written
    setg(p, p, p + s.size());
  }
};

}  // namespace

grpc::Status Upload(pb::MaterialGan::Stub* stub, grpc::ClientContext* ctx,
                    const pb::SubmitHeader& header,
                    const std::vector<UploadFile>& files, pb::Job* job,
                    const UploadProgress& progress) {
  auto writer = stub->SubmitJob(ctx, job);
  pb::SubmitJobRequest request;
  *request.mutable_header() = header;
  bool open = writer->Write(request);
  std::string buffer(kChunkBytes, '\0');
  int64_t sent = 0;
  int done = 0;
  for (const UploadFile& file : files) {
    int64_t offset = 0;
    bool last = false;
    while (open && !last) {
      file.data->read(buffer.data(), static_cast<std::streamsize>(kChunkBytes));
      const std::streamsize n = file.data->gcount();
      // Known before sending, so no empty chunk follows a full one.
      last = file.data->peek() == std::char_traits<char>::eof();
      request.Clear();
      pb::FileChunk* chunk = request.mutable_chunk();
      chunk->set_name(file.name);
      chunk->set_offset(offset);
      chunk->set_data(buffer.data(), static_cast<size_t>(n));
      chunk->set_last(last);
      offset += n;
      open = writer->Write(request);
      sent += n;
      if (progress) progress(sent, done + (last ? 1 : 0));
    }
    ++done;
  }
  writer->WritesDone();
  return writer->Finish();
}

grpc::Status UploadBytes(pb::MaterialGan::Stub* stub, grpc::ClientContext* ctx,
                         pb::SubmitHeader header,
                         const std::map<std::string, std::string>& files,
                         pb::Job* job) {
  const bool list_files = header.files().empty();
  std::vector<std::unique_ptr<StringStream>> streams;
  std::vector<UploadFile> uploads;
  for (const auto& [name, bytes] : files) {
    if (list_files) {
      pb::FileInfo* f = header.add_files();
      f->set_name(name);
      f->set_size(static_cast<int64_t>(bytes.size()));
    }
    streams.push_back(std::make_unique<StringStream>(bytes));
    uploads.push_back({name, streams.back().get()});
  }
  return Upload(stub, ctx, header, uploads, job);
}

}  // namespace mg::client
