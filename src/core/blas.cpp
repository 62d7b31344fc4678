// The process's BLAS, found at run time (include/hyperrl/core/blas.h).
#include "hyperrl/core/blas.h"

#include <dlfcn.h>

#include <climits>
#include <cstdlib>

namespace hyperrl {

namespace {

/// The library that provides sgemm_ (what torch calls), opened without loading anything.
void* gemm_library(Dl_info* where) {
  void* gemm = ::dlsym(RTLD_DEFAULT, "sgemm_");
  if (!gemm || !::dladdr(gemm, where) || !where->dli_fname) return nullptr;
  return ::dlopen(where->dli_fname, RTLD_LAZY | RTLD_NOLOAD);
}

template <class F>
F symbol(void* library, const char* name) {
  return reinterpret_cast<F>(::dlsym(library, name));
}

}  // namespace

void set_blas_threads(int threads) {
  // the sgemm_ provider, and any other OpenBLAS copy first in the search order (a second one can
  // be loaded through libopenblas.so.0 when the alternatives disagree)
  Dl_info where{};
  if (void* lib = gemm_library(&where)) {
    if (auto set = symbol<void (*)(int)>(lib, "openblas_set_num_threads")) set(threads);
    ::dlclose(lib);
  }
  if (auto set = symbol<void (*)(int)>(RTLD_DEFAULT, "openblas_set_num_threads")) set(threads);
}

BlasInfo blas_info() {
  BlasInfo b;
  Dl_info where{};
  void* lib = gemm_library(&where);
  if (!lib) {
    b.library = "none";
    return b;
  }
  char real[PATH_MAX];
  b.library = ::realpath(where.dli_fname, real) ? real : where.dli_fname;  // through alternatives
  if (auto config = symbol<char* (*)()>(lib, "openblas_get_config")) b.config = config();
  if (auto get = symbol<int (*)()>(lib, "openblas_get_num_threads")) b.threads = get();
  ::dlclose(lib);
  return b;
}

std::string describe_blas() {
  const BlasInfo b = blas_info();
  if (b.library == "none") return "none loaded";
  std::string s = b.config.empty() ? std::string("not OpenBLAS") : b.config;
  s += " (" + b.library + ")";
  if (b.threads > 0)
    s += ", " + std::to_string(b.threads) + (b.threads == 1 ? " thread" : " threads");
  return s;
}

}  // namespace hyperrl
