// Output buffers of ray batches: large ones in transparent huge pages (a 1M-ray batch's 64 MB of fresh 4 KB pages cost ~20 ms of page faults).
#include <sys/mman.h>

#include <cstdlib>

#include "appel/raycast.h"

namespace appel {
namespace {

constexpr size_t kHugePage = size_t{2} << 20;
constexpr size_t kHugeFrom = size_t{4} << 20;  // smaller buffers: plain malloc

}  // namespace

void* AllocateRayOutput(size_t bytes) {
  if (bytes < kHugeFrom) return std::malloc(bytes > 0 ? bytes : 1);
  const size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  void* p = std::aligned_alloc(kHugePage, rounded);
  if (p) madvise(p, rounded, MADV_HUGEPAGE);  // advice only: without huge pages it still works
  return p;
}

void FreeRayOutput(void* p) { std::free(p); }

}  // namespace appel
