// Process-wide allocator tuning, called once at the top of main().
#pragma once

#include <malloc.h>

namespace hyperrl {

/// Keeps freed tensor buffers in the heap. With glibc's defaults (dynamic mmap threshold, trim at
/// 128 KiB) every large torch temporary is a fresh mmap plus page faults: PPO updates ran 2–9x and
/// a batch-1024 forward 6x slower here.
inline void tune_allocator() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

}  // namespace hyperrl
