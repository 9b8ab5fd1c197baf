// The SubmitJob header as a client may send it: parsed, then every check
// the server runs before it accepts a byte of data.
#include <cstdint>
#include <string>

#include "core/io/capture_io.h"
#include "server/jobs/job_options.h"
#include "server/upload/upload_receiver.h"
#include "server/util/error_reason.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace pb = ::materialgan::v1;
  pb::SubmitHeader header;
  if (!header.ParseFromArray(data, static_cast<int>(size))) return 0;
  mg::server::UploadLimits limits;
  mg::server::UploadReceiver upload(header, "/nonexistent", limits);
  const mg::Status checked = upload.CheckHeader();
  // What the client reads: the message without the attached reason.
  if (!checked.ok())
    mg::fuzz::CheckRefusalText(mg::server::HumanMessage(checked));
  if (checked.ok() && upload.declared_bytes() > limits.max_bytes)
    __builtin_trap();
  if (mg::server::ValidateJobOptions(header.options()).ok()) {
    (void)mg::server::ValidateJobForCapture(header.options(),
                                            upload.num_images());
    (void)mg::server::ToReconstructOptions(header.options());
  }
  for (const pb::FileInfo& f : header.files()) {
    (void)mg::PhotoViewIndex(f.name());
  }
  return 0;
}
