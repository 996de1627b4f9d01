// Output buffers of ray batches: large ones in transparent huge pages (a 1M-ray batch's 64 MB of fresh 4 KB pages cost ~20 ms of page faults), and freed large ones kept for the next batch (fresh pages, even huge ones, are zeroed by the kernel at their first touch: ~10 ms a 1M-ray eye batch).
#include <sys/mman.h>

#include <cstdlib>
#include <mutex>
#include <vector>

#include "appel/raycast.h"

namespace appel {
namespace {

constexpr size_t kHugePage = size_t{2} << 20;
constexpr size_t kHugeFrom = size_t{4} << 20;  // smaller buffers: plain malloc

struct Block {
  void* p;
  size_t bytes;
};

/// The large blocks handed out and the freed ones kept (oldest first), under one mutex: the Python
/// side frees an output array whenever its last reference goes, from any thread.
struct BlockCache {
  std::mutex mu;
  std::vector<Block> live, kept;
  size_t keptBytes = 0;
};

BlockCache& Cache() {
  static BlockCache* cache = new BlockCache;  // never destroyed: arrays may be freed at interpreter exit
  return *cache;
}

}  // namespace

void* AllocateRayOutput(size_t bytes) {
  if (bytes < kHugeFrom) return std::malloc(bytes > 0 ? bytes : 1);
  const size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  BlockCache& c = Cache();
  {
    const std::lock_guard<std::mutex> lock(c.mu);
    // The smallest kept block that holds the request and is at most twice its size.
    size_t best = c.kept.size();
    for (size_t k = 0; k < c.kept.size(); ++k)
      if (c.kept[k].bytes >= rounded && c.kept[k].bytes <= 2 * rounded &&
          (best == c.kept.size() || c.kept[k].bytes < c.kept[best].bytes))
        best = k;
    if (best < c.kept.size()) {
      const Block b = c.kept[best];
      c.kept.erase(c.kept.begin() + static_cast<std::ptrdiff_t>(best));
      c.keptBytes -= b.bytes;
      c.live.push_back(b);
      return b.p;
    }
  }
  void* p = std::aligned_alloc(kHugePage, rounded);
  if (!p) return nullptr;
  madvise(p, rounded, MADV_HUGEPAGE);  // advice only: without huge pages it still works
  const std::lock_guard<std::mutex> lock(c.mu);
  c.live.push_back({p, rounded});
  return p;
}

void FreeRayOutput(void* p) {
  if (!p) return;
  BlockCache& c = Cache();
  std::vector<void*> release;
  {
    const std::lock_guard<std::mutex> lock(c.mu);
    size_t k = 0;
    while (k < c.live.size() && c.live[k].p != p) ++k;
    if (k == c.live.size()) {  // a small buffer (malloc)
      release.push_back(p);
    } else {
      const Block b = c.live[k];
      c.live[k] = c.live.back();
      c.live.pop_back();
      // Kept with its pages marked free: the kernel may take them back under memory pressure (then
      // the next use faults in zeroed pages, as a fresh buffer would); otherwise they are reused as
      // they are. Every batch writes all of its outputs.
      madvise(b.p, b.bytes, MADV_FREE);
      c.kept.push_back(b);
      c.keptBytes += b.bytes;
      while (c.keptBytes > kRayOutputKeepBytes) {
        c.keptBytes -= c.kept.front().bytes;
        release.push_back(c.kept.front().p);
        c.kept.erase(c.kept.begin());
      }
    }
  }
  for (void* q : release) std::free(q);
}

size_t KeptRayOutputBytes() {
  BlockCache& c = Cache();
  const std::lock_guard<std::mutex> lock(c.mu);
  return c.keptBytes;
}

}  // namespace appel
