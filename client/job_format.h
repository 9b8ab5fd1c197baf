// What mgclient shows a person: a job as a short block, the result of a
// finished job, and job lists as an aligned table. Times are relative to
// `now_ms` (Unix milliseconds) so the text is reproducible in tests.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "materialgan/v1/materialgan.pb.h"

namespace mg::client {

namespace pb = ::materialgan::v1;

// "12.4 s" under a minute, "3m 5s" under an hour, then "1h 2m".
std::string FormatDuration(double seconds);
// "just now", "40 s ago", "3 min ago", "2 h ago", "5 d ago".
std::string FormatAgo(int64_t then_ms, int64_t now_ms);
// Seconds from start to finish, or to `now_ms` while it runs; < 0 unknown.
double JobDurationSeconds(const pb::Job& job, int64_t now_ms);
// "optimise 120/300" for a running job, "" otherwise.
std::string FormatProgress(const pb::Job& job);

// The engine's summary (Job.summary_json) as labelled lines: method and
// start chosen, steps, final losses, held-out error, resolutions, time,
// output files, and one "warning:" line per warning. Unparsable input gives
// one line saying so.
std::string FormatResult(const std::string& summary_json);

// `mgclient get`: times, duration, progress or result, error with its code,
// queue position and ETA.
std::string DescribeJob(const pb::Job& job, int64_t now_ms);

// `mgclient list`: a header and one aligned row per job.
std::string FormatJobTable(const std::vector<pb::Job>& jobs, int64_t now_ms);

// Milliseconds since the Unix epoch, now.
int64_t NowUnixMs();

}  // namespace mg::client
