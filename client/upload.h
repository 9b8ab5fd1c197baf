// The SubmitJob upload (header, then every file in chunks), shared by
// mgclient, the service tests and mgloadtest so that all of them upload the
// way the server expects.
#pragma once

#include <grpcpp/grpcpp.h>

#include <functional>
#include <istream>
#include <map>
#include <string>
#include <vector>

#include "materialgan/v1/materialgan.grpc.pb.h"

namespace mg::client {

namespace pb = ::materialgan::v1;

// Far below the server's 8 MiB message limit, whatever a photo weighs.
constexpr size_t kChunkBytes = 1 << 20;

struct UploadFile {
  std::string name;    // as listed in the header
  std::istream* data;  // read to its end
};

// Called after every chunk written: bytes sent so far, files complete.
using UploadProgress = std::function<void(int64_t bytes, int files)>;

// Streams `header`, then each file in chunks of at most kChunkBytes; `job`
// is the accepted job when the returned status is OK. Stops writing once
// the server ends the call (its status says why).
grpc::Status Upload(pb::MaterialGan::Stub* stub, grpc::ClientContext* ctx,
                    const pb::SubmitHeader& header,
                    const std::vector<UploadFile>& files, pb::Job* job,
                    const UploadProgress& progress = {});

// Upload() of files in memory (name -> bytes, in name order). A header that
// lists no files gets these with their sizes.
grpc::Status UploadBytes(pb::MaterialGan::Stub* stub, grpc::ClientContext* ctx,
                         pb::SubmitHeader header,
                         const std::map<std::string, std::string>& files,
                         pb::Job* job);

}  // namespace mg::client
