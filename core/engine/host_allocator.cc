#include "core/engine/host_allocator.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace mg {

void KeepHostMemory() {
#if defined(__GLIBC__)
  static const bool done = [] {
    // One arena: a thread's own arena maps blocks over 64 MB regardless,
    // and the server's workers are such threads.
    mallopt(M_ARENA_MAX, 1);
    mallopt(M_MMAP_MAX, 0);         // large blocks come from the heap too
    mallopt(M_TRIM_THRESHOLD, -1);  // ... which never shrinks
    mallopt(M_TOP_PAD, 256 << 20);  // and grows in big steps
    return true;
  }();
  (void)done;
#endif
}

}  // namespace mg
