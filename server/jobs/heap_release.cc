#include "server/jobs/heap_release.h"

#include <cstdlib>  // defines __GLIBC__ on glibc, tested below

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace mg::server {

void ReleaseFreeHeap() {
#if defined(__GLIBC__)
  // Unlike the trim threshold, this also returns free pages inside the
  // heap, not only its top.
  malloc_trim(0);
#endif
}

}  // namespace mg::server
