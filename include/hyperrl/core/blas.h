// Which BLAS the process runs, and its thread count (docs/build_and_speed.md, "BLAS"). LibTorch
// calls whatever libblas.so.3 the Debian alternatives select; OpenBLAS reads OPENBLAS_NUM_THREADS
// in its library constructor, before main(), so hyperrl sets the count through OpenBLAS's own API.
// Looked up at run time (dlsym): a process without a BLAS (the Python module, the plain tests)
// reports "none".
#pragma once

#include <string>

namespace hyperrl {

struct BlasInfo {
  std::string library;  // the resolved file that provides sgemm_, or "none"
  std::string config;   // openblas_get_config() where the library is OpenBLAS, else ""
  int threads = 0;      // openblas_get_num_threads(), 0 when not OpenBLAS
};

/// Sets OpenBLAS to `threads` threads (no-op without OpenBLAS).
void set_blas_threads(int threads);
BlasInfo blas_info();
/// "OpenBLAS 0.3.21 ... (openblas-serial/libblas.so.3), 1 thread".
std::string describe_blas();

/// Fortran sgemm_ (column-major), as every BLAS exports it.
using Sgemm = void (*)(const char*, const char*, const int*, const int*, const int*, const float*,
                       const float*, const int*, const float*, const int*, const float*, float*,
                       const int*);

/// The process's sgemm_ (what LibTorch calls), or null when no BLAS is loaded.
Sgemm process_sgemm();

/// An sgemm_ that two threads may call at once and that computes bit for bit what
/// process_sgemm() computes, or null when there is none (then GEMMs stay on one thread). Debian's
/// serial OpenBLAS keeps its packing buffers in unlocked globals, so two threads in it corrupt each
/// other's results (docs/build_and_speed.md §3); the pthread build of the same release, opened at
/// one thread with its own symbols (RTLD_DEEPBIND) beside it, locks them and runs the same kernels.
/// Either is accepted only after a probe GEMM agrees bitwise with process_sgemm(). A process whose
/// BLAS is already OpenBLAS's threaded build gets process_sgemm() itself. Sanitizer builds open
/// nothing (ASan and TSan refuse RTLD_DEEPBIND). Looked up once; `why` (optional) says why null.
Sgemm concurrent_sgemm(std::string* why = nullptr);

}  // namespace hyperrl
