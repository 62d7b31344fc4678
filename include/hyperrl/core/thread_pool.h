// A fixed pool of worker threads that split a row range into contiguous slices, one per worker.
// The slice boundaries depend only on (rows, workers, align), never on timing, so results that are
// computed row by row are identical for any thread count. A hand-off polls for a short while
// before it blocks (thread_pool.cpp), since waking a sleeping thread costs more than a small step.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace hyperrl {

class ThreadPool {
 public:
  /// Slice body: (worker index, first row, one past the last row).
  using Body = std::function<void(int, std::size_t, std::size_t)>;

  /// `threads` >= 1 workers in total; the calling thread acts as worker 0.
  explicit ThreadPool(int threads = 1);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(threads_.size()) + 1; }

  /// Runs body over [0, rows) split into size() contiguous slices whose starts are multiples of
  /// `align` (a slice may be empty). Returns when every slice is done; rethrows a worker's
  /// exception.
  void parallel_for(std::size_t rows, const Body& body, std::size_t align = 1);

  /// [begin, end) of slice `worker` out of `workers` for `rows` rows aligned to `align`.
  static void slice(std::size_t rows, int workers, int worker, std::size_t align,
                    std::size_t* begin, std::size_t* end);

 private:
  void worker_loop(int index);

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_;
  const Body* body_ = nullptr;
  std::size_t rows_ = 0, align_ = 1;
  std::atomic<unsigned long> generation_{0};
  std::atomic<int> pending_{0};
  std::atomic<bool> stop_{false};
  std::exception_ptr error_;
};

/// Runs task(i) for every i in [0, n) on `workers` threads (the calling thread among them), each
/// task whole on one thread, the next index going to the first thread that is free: for a few
/// independent jobs of unequal length (the policies of an evaluation). Returns when every task
/// started is done; after a failure no further task starts, and the failure of the lowest index is
/// rethrown.
void run_tasks(int n, int workers, const std::function<void(int)>& task);

}  // namespace hyperrl
