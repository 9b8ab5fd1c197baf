#!/usr/bin/python3
"""Submits a capture folder to mgserve as a per-pixel job, watches it and
downloads its maps.

  python3 examples/python/submit.py --server HOST:PORT --token T \\
      CAPTURE_DIR OUT_DIR [--iterations N]

Needs Debian's python3-grpcio and python3-grpc-tools: the stubs are generated
from proto/ on first use into a cache folder ($XDG_CACHE_HOME/mgserve, else
~/.cache/mgserve). Exit codes are mgclient's (client/exit_codes.h).
"""

import argparse
import hashlib
import os
import shutil
import sys
import tempfile
import time
import uuid

import grpc

PROTO_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..",
                         "proto")
API_PROTO = "materialgan/v1/materialgan.proto"
# Decoded from a refusal's grpc-status-details-bin (docs/api.md, Errors).
DETAIL_PROTOS = ["google/rpc/status.proto", "google/rpc/error_details.proto"]
CHUNK_BYTES = 1 << 20  # as mgclient sends (client/upload.h)
SUBMIT_TRIES = 5
WATCH_BACKOFF_S = [0.2, 0.5, 1, 2, 5]

EXIT_OK, EXIT_ERROR, EXIT_UNAVAILABLE, EXIT_REJECTED = 0, 1, 3, 4
EXIT_AUTH, EXIT_NOT_FOUND, EXIT_EXHAUSTED = 5, 6, 7
EXIT_JOB_FAILED, EXIT_JOB_CANCELLED = 8, 9
C = grpc.StatusCode
EXIT_FOR_CODE = {
    C.UNAVAILABLE: EXIT_UNAVAILABLE, C.DEADLINE_EXCEEDED: EXIT_UNAVAILABLE,
    C.INVALID_ARGUMENT: EXIT_REJECTED, C.FAILED_PRECONDITION: EXIT_REJECTED,
    C.OUT_OF_RANGE: EXIT_REJECTED, C.ALREADY_EXISTS: EXIT_REJECTED,
    C.UNAUTHENTICATED: EXIT_AUTH, C.PERMISSION_DENIED: EXIT_AUTH,
    C.NOT_FOUND: EXIT_NOT_FOUND, C.RESOURCE_EXHAUSTED: EXIT_EXHAUSTED,
}
# Codes worth retrying when the server sent no RetryInfo (an older server,
# or a proxy in between).
RETRY_CODES = {C.UNAVAILABLE, C.DEADLINE_EXCEEDED, C.ABORTED}


def load_stubs():
    """Generates the Python stubs once per API version; returns the modules."""
    protos = [API_PROTO] + [p for p in DETAIL_PROTOS
                            if os.path.exists(os.path.join(PROTO_DIR, p))]
    digest = hashlib.sha256()
    for p in protos:
        with open(os.path.join(PROTO_DIR, p), "rb") as f:
            digest.update(p.encode() + b"\0" + f.read())
    cache_root = os.environ.get("XDG_CACHE_HOME") or os.path.expanduser(
        "~/.cache")
    cache = os.path.join(cache_root, "mgserve", "python-stubs",
                         digest.hexdigest()[:16])
    if not os.path.isdir(cache):
        from grpc_tools import protoc
        os.makedirs(os.path.dirname(cache), exist_ok=True)
        tmp = tempfile.mkdtemp(dir=os.path.dirname(cache))
        well_known = os.path.join(os.path.dirname(protoc.__file__), "_proto")
        rc = protoc.main(["protoc", "-I" + PROTO_DIR, "-I" + well_known,
                          "-I/usr/include", "--python_out=" + tmp,
                          "--grpc_python_out=" + tmp] + protos)
        if rc != 0:
            shutil.rmtree(tmp)
            sys.exit("protoc failed (%d) on %s" % (rc, " ".join(protos)))
        try:
            os.rename(tmp, cache)  # atomic: a parallel run may have won
        except OSError:
            shutil.rmtree(tmp)
    sys.path.insert(0, cache)
    from materialgan.v1 import materialgan_pb2, materialgan_pb2_grpc
    details = None
    if len(protos) > 1:
        from google.rpc import error_details_pb2, status_pb2
        details = (status_pb2, error_details_pb2)
    return materialgan_pb2, materialgan_pb2_grpc, details


pb, pb_grpc, DETAILS = load_stubs()


class Refusal(Exception):
    """A non-OK status with its google.rpc details, when the server sent them."""

    def __init__(self, err):
        super().__init__(err.details())
        self.code = err.code()
        self.reason, self.metadata, self.retry_s, self.fields = "", {}, None, []
        raw = dict(err.trailing_metadata() or ()).get("grpc-status-details-bin")
        if not (raw and DETAILS):
            return
        status_pb2, errdetails = DETAILS
        for any_msg in status_pb2.Status.FromString(raw).details:
            if any_msg.Is(errdetails.ErrorInfo.DESCRIPTOR):
                info = errdetails.ErrorInfo()
                any_msg.Unpack(info)
                self.reason, self.metadata = info.reason, dict(info.metadata)
            elif any_msg.Is(errdetails.RetryInfo.DESCRIPTOR):
                retry = errdetails.RetryInfo()
                any_msg.Unpack(retry)
                self.retry_s = retry.retry_delay.ToTimedelta().total_seconds()
            elif any_msg.Is(errdetails.BadRequest.DESCRIPTOR):
                bad = errdetails.BadRequest()
                any_msg.Unpack(bad)
                self.fields = [(v.field, v.description)
                               for v in bad.field_violations]

    def retryable(self):
        return self.retry_s is not None or (not self.reason and
                                            self.code in RETRY_CODES)

    def describe(self):
        text = "%s (%s): %s" % (self.reason or self.code.name, self.code.name,
                                str(self))
        text += "".join(" %s=%s" % kv for kv in sorted(self.metadata.items()))
        text += "".join("\n  field %s: %s" % f for f in self.fields)
        return text

    def exit_code(self):
        return EXIT_FOR_CODE.get(self.code, EXIT_ERROR)


def upload_requests(header, files):
    yield pb.SubmitJobRequest(header=header)
    for name, path in files:
        with open(path, "rb") as f:
            offset, data = 0, f.read(CHUNK_BYTES)
            while True:
                following = f.read(CHUNK_BYTES)
                yield pb.SubmitJobRequest(chunk=pb.FileChunk(
                    name=name, data=data, offset=offset, last=not following))
                if not following:
                    break
                offset, data = offset + len(data), following


def submit(stub, auth, capture_dir, options):
    """Uploads the folder; a refusal that says when to retry is retried with
    the same idempotency key, so a job accepted before a lost reply is not
    submitted twice."""
    files = sorted((n, os.path.join(capture_dir, n))
                   for n in os.listdir(capture_dir)
                   if os.path.isfile(os.path.join(capture_dir, n)))
    header = pb.SubmitHeader(
        options=options, idempotency_key="python-example-" + uuid.uuid4().hex,
        label="python-example",
        files=[pb.FileInfo(name=n, size=os.path.getsize(p)) for n, p in files])
    for attempt in range(1, SUBMIT_TRIES + 1):
        try:
            return stub.SubmitJob(upload_requests(header, files), metadata=auth,
                                  wait_for_ready=True, timeout=120)
        except grpc.RpcError as err:
            refusal = Refusal(err)
            if not refusal.retryable() or attempt == SUBMIT_TRIES:
                raise refusal
            delay = refusal.retry_s or WATCH_BACKOFF_S[attempt - 1]
            print("submit refused, retrying in %.1f s: %s" %
                  (delay, refusal.describe()), file=sys.stderr)
            time.sleep(delay)


def watch(stub, auth, job_id, break_after):
    """Follows the job to its end; a broken stream resumes after the last
    event seen (after_seq)."""
    last_seq, resumes, failures, state = 0, 0, 0, pb.JOB_STATE_UNSPECIFIED
    while True:
        stream = stub.WatchJob(pb.WatchJobRequest(id=job_id, after_seq=last_seq),
                               metadata=auth, wait_for_ready=True)
        read, cut = 0, False
        try:
            for event in stream:
                # Seen already: a heartbeat repeats the last seq. (Seqs may
                # skip: a finished job's history keeps no PROGRESS.)
                if event.seq <= last_seq:
                    continue
                last_seq, read, failures = event.seq, read + 1, 0
                if event.kind == pb.STATE:
                    state = event.state
                    print("state", pb.JobState.Name(state), flush=True)
                elif event.kind == pb.WARNING:
                    print("warning:", event.message, flush=True)
                # Cut as a proxy would; stop reading at once, since events
                # already buffered would still arrive after the cancel.
                if break_after and read == break_after:
                    stream.cancel()
                    cut = True
                    break
            if not cut:
                return state, last_seq, resumes
        except grpc.RpcError as err:
            refusal = Refusal(err)
            if not refusal.retryable() or failures == len(WATCH_BACKOFF_S):
                raise refusal
            time.sleep(refusal.retry_s or WATCH_BACKOFF_S[failures])
            failures += 1
        resumes += 1


def safe_path(out_dir, name):
    root = os.path.abspath(out_dir)
    path = os.path.abspath(os.path.join(root, name))
    if os.path.isabs(name) or not path.startswith(root + os.sep):
        raise SystemExit("server sent a file outside OUT_DIR: %r" % name)
    return path


def download(stub, auth, job_id, out_dir):
    written = []
    handles = {}
    try:
        for chunk in stub.DownloadResults(
                pb.DownloadResultsRequest(id=job_id, final_only=True),
                metadata=auth):
            path = safe_path(out_dir, chunk.name)
            if path not in handles:
                os.makedirs(os.path.dirname(path), exist_ok=True)
                handles[path] = open(path, "wb")
            f = handles[path]
            f.seek(chunk.offset)
            f.write(chunk.data)
            if chunk.last:
                f.close()
                if os.path.getsize(path) != chunk.size:
                    raise SystemExit("%s: %d bytes, the server said %d" %
                                     (chunk.name, os.path.getsize(path),
                                      chunk.size))
                written.append(chunk.name)
    except grpc.RpcError as err:
        raise Refusal(err)
    finally:
        for f in handles.values():
            f.close()
    return written


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--server", required=True, help="HOST:PORT")
    parser.add_argument("--token", default=os.environ.get("MG_TOKEN", ""))
    parser.add_argument("--iterations", type=int, default=200)
    parser.add_argument("--resolution", type=int, default=0,
                        help="working size; 0 = the server's default")
    parser.add_argument("--break-stream-after", type=int, default=0,
                        metavar="N",
                        help="drop the watch stream after every N events, to "
                        "exercise resuming")
    parser.add_argument("capture_dir")
    parser.add_argument("out_dir")
    args = parser.parse_args()

    auth = [("authorization", "Bearer " + args.token)] if args.token else []
    stub = pb_grpc.MaterialGanStub(grpc.insecure_channel(args.server))
    options = pb.JobOptions(method=pb.PERPIXEL, iterations=args.iterations,
                            working_resolution=args.resolution)
    try:
        job = submit(stub, auth, args.capture_dir, options)
        print("submitted", job.id, flush=True)
        state, events, resumes = watch(stub, auth, job.id,
                                       args.break_stream_after)
        job = stub.GetJob(pb.GetJobRequest(id=job.id), metadata=auth)
        if state == pb.FAILED:
            print("job FAILED (%s): %s" % (pb.JobErrorCode.Name(job.error_code),
                                           job.error), file=sys.stderr)
            return EXIT_JOB_FAILED
        if state == pb.CANCELLED:
            print("job CANCELLED", file=sys.stderr)
            return EXIT_JOB_CANCELLED
        files = download(stub, auth, job.id, args.out_dir)
    except (Refusal, grpc.RpcError) as err:
        refusal = err if isinstance(err, Refusal) else Refusal(err)
        print("refused:", refusal.describe(), file=sys.stderr)
        return refusal.exit_code()
    print("job %s SUCCEEDED: events to seq %d, %d resumed watches, files %s" %
          (job.id, events, resumes, " ".join(sorted(files))))
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
