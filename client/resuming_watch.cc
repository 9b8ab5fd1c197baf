#include "client/resuming_watch.h"

#include "client/backoff.h"
#include "materialgan/v1/materialgan.grpc.pb.h"

namespace mg::client {

grpc::Status WatchResuming(
    const Connection& c, const std::string& id,
    const std::function<void(const pb::JobEvent&)>& on_event) {
  auto stub = pb::MaterialGan::NewStub(c.channel());
  pb::WatchJobRequest request;
  request.set_id(id);
  Backoff backoff;
  while (true) {
    c.WaitUntilConnected();
    auto ctx = c.Context(false);
    auto reader = stub->WatchJob(ctx.get(), request);
    pb::JobEvent event;
    while (reader->Read(&event)) {
      request.set_after_seq(std::max(request.after_seq(), event.seq()));
      backoff.Reset();
      on_event(event);
    }
    grpc::Status s = reader->Finish();
    if (s.ok() || !backoff.Retry(s)) return s;
  }
}

}  // namespace mg::client
