// Fixed worker pool with deterministic contiguous slicing. A hand-off spins briefly before it
// blocks: on the virtual machines we measure on, a condition-variable wake-up costs tens of
// microseconds (docs/build_and_speed.md §5), more than a 64-row env step takes, so workers and the
// caller first poll the generation / pending counters for up to kSpin and only then sleep. The
// mutex and condition variables remain the blocking path; spinning never changes what runs.
#include "hyperrl/core/thread_pool.h"

#include <algorithm>
#include <chrono>
#include <thread>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define HYPERRL_PAUSE() _mm_pause()
#elif defined(__aarch64__)
#define HYPERRL_PAUSE() asm volatile("yield")
#else
#define HYPERRL_PAUSE() ((void)0)
#endif

namespace hyperrl {
namespace {

// How long a worker or the caller polls before it blocks. Long enough to bridge the gap between
// two env steps of a rollout (a policy forward), short enough that an idle pool stops burning a
// core within a fraction of a millisecond (e.g. while the PPO update runs).
constexpr std::chrono::microseconds kSpin{50};

/// Polls `done()` for up to kSpin; true when it became true.
template <class Done>
bool spin_until(Done&& done) {
  const auto until = std::chrono::steady_clock::now() + kSpin;
  for (;;) {
    for (int k = 0; k < 64; ++k) {
      if (done()) return true;
      HYPERRL_PAUSE();
    }
    if (std::chrono::steady_clock::now() >= until) return done();
    std::this_thread::yield();  // another runnable thread (torch's, a second job) goes first
  }
}

}  // namespace

ThreadPool::ThreadPool(int threads) {
  const int extra = std::max(threads, 1) - 1;
  threads_.reserve(static_cast<std::size_t>(extra));
  for (int i = 0; i < extra; ++i) threads_.emplace_back([this, i] { worker_loop(i + 1); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true, std::memory_order_release);
  }
  start_cv_.notify_all();
  for (auto& t : threads_) t.join();
}

void ThreadPool::slice(std::size_t rows, int workers, int worker, std::size_t align,
                       std::size_t* begin, std::size_t* end) {
  // Split in units of `align` rows; the first (units % workers) slices get one unit more.
  const std::size_t units = (rows + align - 1) / align;
  const std::size_t w = static_cast<std::size_t>(workers);
  const std::size_t k = static_cast<std::size_t>(worker);
  const std::size_t base = units / w, rem = units % w;
  const std::size_t u0 = k * base + std::min(k, rem);
  const std::size_t u1 = u0 + base + (k < rem ? 1 : 0);
  *begin = std::min(u0 * align, rows);
  *end = std::min(u1 * align, rows);
}

void ThreadPool::parallel_for(std::size_t rows, const Body& body, std::size_t align) {
  if (align == 0) align = 1;
  if (threads_.empty()) {
    body(0, 0, rows);
    return;
  }
  {
    // the job is published under the mutex (for workers about to block) and by the release
    // increment of generation_ (for workers that poll it)
    std::lock_guard<std::mutex> lock(mutex_);
    body_ = &body;
    rows_ = rows;
    align_ = align;
    error_ = nullptr;
    pending_.store(static_cast<int>(threads_.size()), std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
  }
  start_cv_.notify_all();
  // The calling thread does slice 0.
  std::exception_ptr own_error;
  try {
    std::size_t b, e;
    slice(rows, size(), 0, align, &b, &e);
    if (b < e) body(0, b, e);
  } catch (...) {
    own_error = std::current_exception();
  }
  auto all_done = [this] { return pending_.load(std::memory_order_acquire) == 0; };
  if (!spin_until(all_done)) {
    std::unique_lock<std::mutex> lock(mutex_);
    done_cv_.wait(lock, all_done);
  }
  std::lock_guard<std::mutex> lock(mutex_);  // error_ was written under it
  body_ = nullptr;
  if (own_error) std::rethrow_exception(own_error);
  if (error_) std::rethrow_exception(error_);
}

void ThreadPool::worker_loop(int index) {
  unsigned long seen = 0;
  auto has_job = [&] {
    return stop_.load(std::memory_order_acquire) ||
           generation_.load(std::memory_order_acquire) != seen;
  };
  for (;;) {
    const Body* body;
    std::size_t rows, align;
    {
      const bool ready = spin_until(has_job);
      std::unique_lock<std::mutex> lock(mutex_);
      if (!ready) start_cv_.wait(lock, has_job);
      if (stop_.load(std::memory_order_relaxed)) return;
      seen = generation_.load(std::memory_order_relaxed);
      body = body_;
      rows = rows_;
      align = align_;
    }
    std::exception_ptr err;
    try {
      std::size_t b, e;
      slice(rows, size(), index, align, &b, &e);
      if (b < e) (*body)(index, b, e);
    } catch (...) {
      err = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (err && !error_) error_ = err;
      if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) done_cv_.notify_one();
    }
  }
}

void run_tasks(int n, int workers, const std::function<void(int)>& task) {
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::vector<std::exception_ptr> errors(static_cast<size_t>(std::max(n, 0)));
  const auto work = [&] {
    for (int i; !failed && (i = next++) < n;) {
      try {
        task(i);
      } catch (...) {
        errors[static_cast<size_t>(i)] = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> threads;
  for (int w = 1; w < std::min(workers, n); ++w) threads.emplace_back(work);
  work();
  for (auto& t : threads) t.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace hyperrl
