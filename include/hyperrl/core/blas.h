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

}  // namespace hyperrl
