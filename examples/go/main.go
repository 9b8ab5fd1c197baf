// Command go submits a capture folder to mgserve as a per-pixel job,
// watches it and downloads its maps.
//
//	go run ./examples/go --server HOST:PORT --token T CAPTURE_DIR OUT_DIR [--iterations N]
//
// Built offline against Debian's Go sources: examples/go/prepare (run by the
// build) generates the API's Go code into gen/go/ and links vendor/ to
// /usr/share/gocode. Exit codes are mgclient's (client/exit_codes.h).
package main

import (
	"context"
	"crypto/rand"
	"encoding/hex"
	"errors"
	"flag"
	"fmt"
	"io"
	"os"
	"path/filepath"
	"sort"
	"strings"
	"time"

	"google.golang.org/genproto/googleapis/rpc/errdetails"
	"google.golang.org/grpc"
	"google.golang.org/grpc/codes"
	"google.golang.org/grpc/metadata"
	"google.golang.org/grpc/status"

	pb "mgserve/gen/go/materialgan/v1"
)

const (
	chunkBytes  = 1 << 20 // as mgclient sends (client/upload.h)
	submitTries = 5
)

var backoff = []time.Duration{200 * time.Millisecond, 500 * time.Millisecond,
	time.Second, 2 * time.Second, 5 * time.Second}

const (
	exitOK = iota
	exitError
	exitUsage
	exitUnavailable
	exitRejected
	exitAuth
	exitNotFound
	exitExhausted
	exitJobFailed
	exitJobCancelled
)

var exitForCode = map[codes.Code]int{
	codes.Unavailable: exitUnavailable, codes.DeadlineExceeded: exitUnavailable,
	codes.InvalidArgument: exitRejected, codes.FailedPrecondition: exitRejected,
	codes.OutOfRange: exitRejected, codes.AlreadyExists: exitRejected,
	codes.Unauthenticated: exitAuth, codes.PermissionDenied: exitAuth,
	codes.NotFound: exitNotFound, codes.ResourceExhausted: exitExhausted,
}

// Codes worth retrying when the server sent no RetryInfo (an older server,
// or a proxy in between).
var retryCodes = map[codes.Code]bool{
	codes.Unavailable: true, codes.DeadlineExceeded: true, codes.Aborted: true,
}

// refusal is a non-OK status with its google.rpc details, when sent.
type refusal struct {
	st     *status.Status
	info   *errdetails.ErrorInfo
	retry  *time.Duration
	fields []*errdetails.BadRequest_FieldViolation
}

func refusalOf(err error) *refusal {
	var r *refusal
	if errors.As(err, &r) {
		return r
	}
	r = &refusal{st: status.Convert(err)}
	for _, d := range r.st.Details() {
		switch d := d.(type) {
		case *errdetails.ErrorInfo:
			r.info = d
		case *errdetails.RetryInfo:
			delay := d.GetRetryDelay().AsDuration()
			r.retry = &delay
		case *errdetails.BadRequest:
			r.fields = d.GetFieldViolations()
		}
	}
	return r
}

func (r *refusal) Error() string {
	reason := r.st.Code().String()
	if r.info != nil {
		reason = r.info.GetReason()
	}
	text := fmt.Sprintf("%s (%s): %s", reason, r.st.Code(), r.st.Message())
	if r.info != nil {
		keys := make([]string, 0, len(r.info.GetMetadata()))
		for k := range r.info.GetMetadata() {
			keys = append(keys, k)
		}
		sort.Strings(keys)
		for _, k := range keys {
			text += fmt.Sprintf(" %s=%s", k, r.info.GetMetadata()[k])
		}
	}
	for _, f := range r.fields {
		text += fmt.Sprintf("\n  field %s: %s", f.GetField(), f.GetDescription())
	}
	return text
}

func (r *refusal) retryable() bool {
	return r.retry != nil || (r.info == nil && retryCodes[r.st.Code()])
}

func (r *refusal) delay(attempt int) time.Duration {
	if r.retry != nil {
		return *r.retry
	}
	return backoff[attempt]
}

func upload(ctx context.Context, client pb.MaterialGanClient,
	header *pb.SubmitHeader, paths []string) (*pb.Job, error) {
	ctx, cancel := context.WithTimeout(ctx, 2*time.Minute)
	defer cancel()
	stream, err := client.SubmitJob(ctx, grpc.WaitForReady(true))
	if err != nil {
		return nil, err
	}
	// A failed Send means the server ended the call: CloseAndRecv has why.
	send := func(req *pb.SubmitJobRequest) bool { return stream.Send(req) == nil }
	ok := send(&pb.SubmitJobRequest{Part: &pb.SubmitJobRequest_Header{Header: header}})
	for i := 0; ok && i < len(paths); i++ {
		data, err := os.ReadFile(paths[i])
		if err != nil {
			return nil, err
		}
		for offset := 0; ok; {
			end := offset + chunkBytes
			if end > len(data) {
				end = len(data)
			}
			ok = send(&pb.SubmitJobRequest{Part: &pb.SubmitJobRequest_Chunk{
				Chunk: &pb.FileChunk{Name: header.Files[i].Name, Data: data[offset:end],
					Offset: int64(offset), Last: end == len(data)}}})
			if offset = end; offset == len(data) {
				break
			}
		}
	}
	return stream.CloseAndRecv()
}

// submit retries a refusal that says when to retry with the same
// idempotency key, so a job accepted before a lost reply is not submitted
// twice.
func submit(ctx context.Context, client pb.MaterialGanClient, captureDir string,
	options *pb.JobOptions) (*pb.Job, error) {
	entries, err := os.ReadDir(captureDir)
	if err != nil {
		return nil, err
	}
	key := make([]byte, 16)
	if _, err := rand.Read(key); err != nil {
		return nil, err
	}
	header := &pb.SubmitHeader{Options: options, Label: "go-example",
		IdempotencyKey: "go-example-" + hex.EncodeToString(key)}
	var paths []string
	for _, e := range entries {
		info, err := e.Info()
		if err != nil {
			return nil, err
		}
		if info.Mode().IsRegular() {
			header.Files = append(header.Files, &pb.FileInfo{Name: e.Name(), Size: info.Size()})
			paths = append(paths, filepath.Join(captureDir, e.Name()))
		}
	}
	for attempt := 1; ; attempt++ {
		job, err := upload(ctx, client, header, paths)
		if err == nil {
			return job, nil
		}
		r := refusalOf(err)
		if !r.retryable() || attempt == submitTries {
			return nil, r
		}
		fmt.Fprintf(os.Stderr, "submit refused, retrying in %v: %v\n", r.delay(attempt-1), r)
		time.Sleep(r.delay(attempt - 1))
	}
}

type watched struct {
	state            pb.JobState
	lastSeq, resumes int64
}

// watch follows the job to its end; a broken stream resumes after the last
// event seen (after_seq).
func watch(ctx context.Context, client pb.MaterialGanClient, id string,
	breakAfter int) (watched, error) {
	var w watched
	failures := 0
	for {
		streamCtx, cancel := context.WithCancel(ctx)
		stream, err := client.WatchJob(streamCtx,
			&pb.WatchJobRequest{Id: id, AfterSeq: w.lastSeq}, grpc.WaitForReady(true))
		read, cut := 0, false
		for err == nil {
			var event *pb.JobEvent
			if event, err = stream.Recv(); err != nil {
				break
			}
			// Seen already: a heartbeat repeats the last seq. (Seqs may
			// skip: a finished job's history keeps no PROGRESS.)
			if event.Seq <= w.lastSeq {
				continue
			}
			w.lastSeq, read, failures = event.Seq, read+1, 0
			switch event.Kind {
			case pb.EventKind_STATE:
				w.state = event.State
				fmt.Println("state", w.state)
			case pb.EventKind_WARNING:
				fmt.Println("warning:", event.Message)
			}
			// Cut as a proxy would; stop reading at once, since events
			// already buffered would still arrive after the cancel.
			if breakAfter > 0 && read == breakAfter {
				cut = true
				break
			}
		}
		cancel()
		if !cut {
			if err == io.EOF {
				return w, nil
			}
			r := refusalOf(err)
			if !r.retryable() || failures == len(backoff) {
				return w, r
			}
			time.Sleep(r.delay(failures))
			failures++
		}
		w.resumes++
	}
}

func safePath(outDir, name string) (string, error) {
	root, err := filepath.Abs(outDir)
	if err != nil {
		return "", err
	}
	path := filepath.Join(root, name)
	if filepath.IsAbs(name) || !strings.HasPrefix(path, root+string(filepath.Separator)) {
		return "", fmt.Errorf("server sent a file outside OUT_DIR: %q", name)
	}
	return path, nil
}

func download(ctx context.Context, client pb.MaterialGanClient, id, outDir string) ([]string, error) {
	stream, err := client.DownloadResults(ctx, &pb.DownloadResultsRequest{Id: id, FinalOnly: true})
	if err != nil {
		return nil, err
	}
	open := map[string]*os.File{}
	defer func() {
		for _, f := range open {
			f.Close()
		}
	}()
	var written []string
	for {
		chunk, err := stream.Recv()
		if err == io.EOF {
			return written, nil
		}
		if err != nil {
			return nil, err
		}
		path, err := safePath(outDir, chunk.Name)
		if err != nil {
			return nil, err
		}
		f := open[path]
		if f == nil {
			if err := os.MkdirAll(filepath.Dir(path), 0o755); err != nil {
				return nil, err
			}
			if f, err = os.Create(path); err != nil {
				return nil, err
			}
			open[path] = f
		}
		if _, err := f.WriteAt(chunk.Data, chunk.Offset); err != nil {
			return nil, err
		}
		if chunk.Last {
			delete(open, path)
			if err := f.Close(); err != nil {
				return nil, err
			}
			info, err := os.Stat(path)
			if err != nil {
				return nil, err
			}
			if info.Size() != chunk.Size {
				return nil, fmt.Errorf("%s: %d bytes, the server said %d", chunk.Name, info.Size(), chunk.Size)
			}
			written = append(written, chunk.Name)
		}
	}
}

// parseInterspersed parses flags before and after the positional
// arguments (the flag package stops at the first one) and returns those.
func parseInterspersed(flags *flag.FlagSet, args []string) ([]string, error) {
	var positional []string
	for {
		if err := flags.Parse(args); err != nil {
			return nil, err
		}
		if flags.NArg() == 0 {
			return positional, nil
		}
		positional = append(positional, flags.Arg(0))
		args = flags.Args()[1:]
	}
}

func run() int {
	server := flag.String("server", "", "HOST:PORT")
	token := flag.String("token", os.Getenv("MG_TOKEN"), "bearer token")
	iterations := flag.Int("iterations", 200, "optimiser steps")
	resolution := flag.Int("resolution", 0, "working size; 0 = the server's default")
	breakAfter := flag.Int("break-stream-after", 0,
		"drop the watch stream after every N events, to exercise resuming")
	args, err := parseInterspersed(flag.CommandLine, os.Args[1:])
	if err != nil || *server == "" || len(args) != 2 {
		fmt.Fprintln(os.Stderr, "usage: go run ./examples/go --server HOST:PORT [--token T] "+
			"[--iterations N] CAPTURE_DIR OUT_DIR")
		return exitUsage
	}
	conn, err := grpc.Dial(*server, grpc.WithInsecure())
	if err != nil {
		fmt.Fprintln(os.Stderr, err)
		return exitUsage
	}
	defer conn.Close()
	client := pb.NewMaterialGanClient(conn)
	ctx := context.Background()
	if *token != "" {
		ctx = metadata.AppendToOutgoingContext(ctx, "authorization", "Bearer "+*token)
	}
	options := &pb.JobOptions{Method: pb.Method_PERPIXEL, Iterations: int32(*iterations),
		WorkingResolution: int32(*resolution)}

	fail := func(err error) int {
		var r *refusal
		if _, isStatus := status.FromError(err); errors.As(err, &r) || isStatus {
			r = refusalOf(err)
			fmt.Fprintln(os.Stderr, "refused:", r)
			if code, ok := exitForCode[r.st.Code()]; ok {
				return code
			}
		} else {
			fmt.Fprintln(os.Stderr, err)
		}
		return exitError
	}
	job, err := submit(ctx, client, args[0], options)
	if err != nil {
		return fail(err)
	}
	fmt.Println("submitted", job.Id)
	w, err := watch(ctx, client, job.Id, *breakAfter)
	if err != nil {
		return fail(err)
	}
	if job, err = client.GetJob(ctx, &pb.GetJobRequest{Id: job.Id}); err != nil {
		return fail(err)
	}
	switch w.state {
	case pb.JobState_FAILED:
		fmt.Fprintf(os.Stderr, "job FAILED (%s): %s\n", job.ErrorCode, job.Error)
		return exitJobFailed
	case pb.JobState_CANCELLED:
		fmt.Fprintln(os.Stderr, "job CANCELLED")
		return exitJobCancelled
	}
	files, err := download(ctx, client, job.Id, args[1])
	if err != nil {
		return fail(err)
	}
	sort.Strings(files)
	fmt.Printf("job %s SUCCEEDED: events to seq %d, %d resumed watches, files %s\n",
		job.Id, w.lastSeq, w.resumes, strings.Join(files, " "))
	return exitOK
}

func main() { os.Exit(run()) }
