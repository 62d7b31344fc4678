// Fixed worker pool with deterministic contiguous slicing.
#include "hyperrl/core/thread_pool.h"

#include <algorithm>

namespace hyperrl {

ThreadPool::ThreadPool(int threads) {
  const int extra = std::max(threads, 1) - 1;
  threads_.reserve(static_cast<std::size_t>(extra));
  for (int i = 0; i < extra; ++i) threads_.emplace_back([this, i] { worker_loop(i + 1); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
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
    std::lock_guard<std::mutex> lock(mutex_);
    body_ = &body;
    rows_ = rows;
    align_ = align;
    pending_ = static_cast<int>(threads_.size());
    error_ = nullptr;
    ++generation_;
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
  std::unique_lock<std::mutex> lock(mutex_);
  done_cv_.wait(lock, [this] { return pending_ == 0; });
  body_ = nullptr;
  if (own_error) std::rethrow_exception(own_error);
  if (error_) std::rethrow_exception(error_);
}

void ThreadPool::worker_loop(int index) {
  unsigned long seen = 0;
  for (;;) {
    const Body* body;
    std::size_t rows, align;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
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
      if (--pending_ == 0) done_cv_.notify_one();
    }
  }
}

}  // namespace hyperrl
