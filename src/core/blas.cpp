// The process's BLAS, found at run time (include/hyperrl/core/blas.h).
#include "hyperrl/core/blas.h"

#include <dlfcn.h>

#include <climits>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <vector>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define HYPERRL_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define HYPERRL_SANITIZED 1
#endif
#endif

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

Sgemm process_sgemm() { return reinterpret_cast<Sgemm>(::dlsym(RTLD_DEFAULT, "sgemm_")); }

namespace {

// Whether f computes what process_sgemm() does, bit for bit, on GEMMs of a PPO minibatch's shapes
// in every transpose combination.
bool agrees_with_process(Sgemm f) {
  const Sgemm ref = process_sgemm();
  if (!ref || !f) return false;
  uint32_t state = 12345u;
  auto next = [&] {
    state = state * 1664525u + 1013904223u;
    return static_cast<float>(static_cast<int32_t>(state >> 8) - (1 << 23)) / (1 << 23);
  };
  const int shapes[][3] = {{64, 1024, 64}, {64, 64, 1024}, {37, 53, 71}, {4, 1024, 64}};
  for (const auto& sh : shapes) {
    const int m = sh[0], n = sh[1], k = sh[2];
    std::vector<float> a(static_cast<size_t>(m) * k), b(static_cast<size_t>(k) * n);
    for (float& x : a) x = next();
    for (float& x : b) x = next();
    for (const char* t : {"NN", "NT", "TN", "TT"}) {
      const int lda = t[0] == 'N' ? m : k, ldb = t[1] == 'N' ? k : n;
      const float one = 1.0f, half = 0.5f;
      std::vector<float> c1(static_cast<size_t>(m) * n, 0.25f), c2 = c1;
      ref(&t[0], &t[1], &m, &n, &k, &one, a.data(), &lda, b.data(), &ldb, &half, c1.data(), &m);
      f(&t[0], &t[1], &m, &n, &k, &one, a.data(), &lda, b.data(), &ldb, &half, c2.data(), &m);
      if (std::memcmp(c1.data(), c2.data(), c1.size() * sizeof(float)) != 0) return false;
    }
  }
  return true;
}

Sgemm find_concurrent_sgemm(std::string* why) {
  const BlasInfo b = blas_info();
  if (b.library == "none") return *why = "no BLAS is loaded", nullptr;
  if (b.config.rfind("OpenBLAS", 0) != 0)
    return *why = "the BLAS (" + b.library + ") is not OpenBLAS: its thread safety is unknown",
           nullptr;
  if (b.config.find("SINGLE_THREADED") == std::string::npos) {  // the threaded build: it locks
    if (agrees_with_process(process_sgemm())) return process_sgemm();
    return *why = "the process's BLAS disagrees with itself on the probe", nullptr;
  }
#ifdef HYPERRL_SANITIZED
  return *why = "a sanitizer build does not open a second BLAS (RTLD_DEEPBIND)", nullptr;
#else
  // the serial build's sibling directory: .../openblas-serial/x -> .../openblas-pthread/
  const std::string dir = b.library.substr(0, b.library.rfind('/'));
  const std::string parent = dir.substr(0, dir.rfind('/'));
  const std::string path = parent + "/openblas-pthread/libopenblas.so.0";
  // one thread from the library's constructor on: it reads the variable while it loads
  const char* old = std::getenv("OPENBLAS_NUM_THREADS");
  const std::string saved = old ? old : "";
  ::setenv("OPENBLAS_NUM_THREADS", "1", 1);
  void* lib = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
  if (old)
    ::setenv("OPENBLAS_NUM_THREADS", saved.c_str(), 1);
  else
    ::unsetenv("OPENBLAS_NUM_THREADS");
  if (!lib) return *why = "no thread-safe OpenBLAS at " + path + " (libopenblas0-pthread)", nullptr;
  if (auto set = symbol<void (*)(int)>(lib, "openblas_set_num_threads")) set(1);
  const auto f = symbol<Sgemm>(lib, "sgemm_");
  if (!agrees_with_process(f)) {
    ::dlclose(lib);
    return *why = path + " does not compute what " + b.library + " does", nullptr;
  }
  return f;  // kept open for the process's lifetime
#endif
}

}  // namespace

Sgemm concurrent_sgemm(std::string* why) {
  static std::once_flag once;
  static Sgemm f = nullptr;
  static std::string reason;
  std::call_once(once, [] { f = find_concurrent_sgemm(&reason); });
  if (why) *why = f ? "" : reason;
  return f;
}

}  // namespace hyperrl
