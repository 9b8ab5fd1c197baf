// Gives the heap's free pages back to the system between jobs (issue 25).
// core/engine/host_allocator.cc keeps every freed byte for the next step's
// tensors (no trimming, no mmap), which a running job wants and an idle
// server does not: one large job would otherwise keep its peak resident
// for good, and a pod sized for the idle server is killed at the next one.
#pragma once

namespace mg::server {

// malloc_trim(0) on glibc, nothing elsewhere. Call when no job runs: a
// running job would fault the returned pages back in.
void ReleaseFreeHeap();

}  // namespace mg::server
