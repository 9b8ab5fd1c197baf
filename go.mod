// The Go example (examples/go) builds offline in vendor mode against
// Debian's Go sources: examples/go/prepare writes vendor/ (links into
// /usr/share/gocode) and gen/go/ (the API's generated code). The versions are
// Debian bookworm's golang-google-grpc-dev, golang-google-protobuf-dev and
// golang-google-genproto-dev (a snapshot: 0.0~git20200413.b5235f6).
module mgserve

go 1.16

require (
	google.golang.org/genproto v0.0.0-debian.20200413.b5235f6
	google.golang.org/grpc v1.33.3
	google.golang.org/protobuf v1.28.1
)
