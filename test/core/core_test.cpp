// core: the random generator (reference vectors, fixed draw counts), the thread pool's slicing and
// hand-offs, and the kernels' sin/cos against the C library.
#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "hyperrl/core/rng.h"
#include "hyperrl/core/thread_pool.h"
#include "hyperrl/core/vmath.h"  // only vmath::sincos is used here (plain C++)

using hyperrl::Rng;
using hyperrl::ThreadPool;

TEST_CASE("rng: xoshiro256++ matches the reference algorithm", "[unit][core]") {
  // Blackman & Vigna's reference with state {1, 2, 3, 4}: first output rotl(1 + 4, 23) + 1.
  Rng r;
  const uint64_t s[4] = {1, 2, 3, 4};
  r.set_state(s);
  CHECK(r.next_u64() == 41943041ULL);
  // Second output, from an independent Python transcription of the reference xoshiro256plusplus.c.
  CHECK(r.next_u64() == 58720359ULL);
}

TEST_CASE("rng: splitmix64 matches the reference vector", "[unit][core]") {
  // SplitMix64 seeded with 0: the first output of Vigna's splitmix64.c is 0xE220A8397B1DCDAF.
  CHECK(hyperrl::splitmix64(0) == 0xE220A8397B1DCDAFULL);
}

TEST_CASE("rng: streams are reproducible and distinct", "[unit][core]") {
  Rng a(7, 3), b(7, 3), c(7, 4), d(8, 3);
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.next_u64();
    CHECK(x == b.next_u64());
    CHECK(x != c.next_u64());
    CHECK(x != d.next_u64());
  }
}

TEST_CASE("rng: uniform and normal moments", "[unit][core]") {
  Rng r(1, 1);
  const int n = 200000;
  double su = 0, sn = 0, sn2 = 0, umin = 1, umax = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    su += u;
    const double z = r.normal();
    sn += z;
    sn2 += z * z;
  }
  CHECK(umin >= 0.0);
  CHECK(umax < 1.0);
  CHECK(su / n == Approx(0.5).margin(0.005));   // 4 sigma of 1/sqrt(12 n)
  CHECK(sn / n == Approx(0.0).margin(0.01));    // 4.5 sigma
  CHECK(sn2 / n == Approx(1.0).margin(0.015));  // 4.7 sigma of sqrt(2/n)
}

TEST_CASE("rng: each draw consumes a fixed number of words", "[unit][core]") {
  Rng a(5, 0), b(5, 0);
  (void)a.normal();
  (void)b.next_u64();
  (void)b.next_u64();
  CHECK(a.next_u64() == b.next_u64());
  (void)a.uniform(-3, 3);
  (void)a.below(17);
  (void)b.next_u64();
  (void)b.next_u64();
  CHECK(a.next_u64() == b.next_u64());
}

TEST_CASE("thread pool: slices tile the range, aligned, for any worker count", "[unit][core]") {
  for (std::size_t rows : {0u, 1u, 7u, 8u, 9u, 64u, 4097u}) {
    for (int workers : {1, 2, 3, 8}) {
      std::size_t next = 0;
      for (int w = 0; w < workers; ++w) {
        std::size_t b, e;
        ThreadPool::slice(rows, workers, w, 8, &b, &e);
        CHECK(b == next);
        CHECK(e >= b);
        CHECK((b % 8 == 0 || b == rows));
        next = e;
      }
      CHECK(next == rows);
    }
  }
}

TEST_CASE("thread pool: every row is visited once, exceptions propagate", "[unit][core]") {
  ThreadPool pool(3);
  CHECK(pool.size() == 3);
  std::vector<int> hits(1000, 0);
  for (int rep = 0; rep < 50; ++rep) {
    pool.parallel_for(
        hits.size(),
        [&](int, std::size_t b, std::size_t e) {
          for (std::size_t i = b; i < e; ++i) hits[i] += 1;
        },
        8);
  }
  CHECK(std::all_of(hits.begin(), hits.end(), [](int h) { return h == 50; }));
  CHECK_THROWS_AS(pool.parallel_for(100,
                                    [](int w, std::size_t, std::size_t) {
                                      if (w == 2) throw std::runtime_error("boom");
                                    }),
                  std::runtime_error);
  // The pool still works after an exception.
  std::atomic<int> rows{0};
  pool.parallel_for(10,
                    [&](int, std::size_t b, std::size_t e) { rows += static_cast<int>(e - b); });
  CHECK(rows == 10);
}

TEST_CASE("run_tasks: every task once, on several threads, and the lowest failure rethrown",
          "[unit][core]") {
  for (int workers : {1, 2, 3, 8}) {
    INFO(workers << " workers");
    std::vector<std::atomic<int>> runs(17);
    std::vector<std::thread::id> who(17);
    hyperrl::run_tasks(17, workers, [&](int i) {
      ++runs[static_cast<std::size_t>(i)];
      who[static_cast<std::size_t>(i)] = std::this_thread::get_id();
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    });
    for (const auto& r : runs) CHECK(r == 1);
    std::vector<std::thread::id> distinct(who);
    std::sort(distinct.begin(), distinct.end());
    const auto n = std::unique(distinct.begin(), distinct.end()) - distinct.begin();
    CHECK(n <= std::min(workers, 17));
    if (workers == 1) CHECK(n == 1);  // the calling thread alone
  }
  hyperrl::run_tasks(0, 2, [](int) { FAIL("no task to run"); });
  // tasks 3 and 5 fail: no task starts after a failure, and task 3's is the one rethrown
  std::atomic<int> started{0};
  try {
    hyperrl::run_tasks(40, 1, [&](int i) {
      ++started;
      if (i == 3 || i == 5) throw std::runtime_error("task " + std::to_string(i));
    });
    FAIL("nothing was thrown");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()) == "task 3");
  }
  CHECK(started == 4);  // tasks 0..3 on the one thread
}

TEST_CASE("thread pool: hand-offs after a long idle (blocking) and back to back (polling)",
          "[unit][core]") {
  // A pool polls for a short while before its threads block; both paths must run every slice.
  ThreadPool pool(2);
  std::vector<int> hits(64, 0);
  auto body = [&](int, std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) hits[i] += 1;
  };
  for (int rep = 0; rep < 6; ++rep) {
    if (rep % 2 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));  // workers block
    for (int k = 0; k < 200; ++k) pool.parallel_for(hits.size(), body, 8);        // workers poll
  }
  CHECK(std::all_of(hits.begin(), hits.end(), [](int h) { return h == 1200; }));
  // a worker's exception after an idle spell still reaches the caller
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  CHECK_THROWS_AS(pool.parallel_for(64,
                                    [](int w, std::size_t, std::size_t) {
                                      if (w == 1) throw std::runtime_error("late boom");
                                    }),
                  std::runtime_error);
}

TEST_CASE("vmath::sincos agrees with glibc's sin and cos", "[unit][core]") {
  // The batched kernels' sin/cos (one Cody-Waite reduction, fdlibm's polynomials) against the C
  // library: within 2 ulp over every range the simulator can see (Euler angles, course, noise
  // phases; |x| up to 1e5 rad), exact at 0, NaN for NaN and ±inf.
  auto ulps = [](double got, double want) {
    const double a = std::fabs(want);
    const double ulp = std::nextafter(a, HUGE_VAL) - a;
    return std::fabs(got - want) / ulp;
  };
  hyperrl::Rng rng(11, 0);
  double worst = 0.0;
  for (double range : {0.8, 3.2, 10.0, 100.0, 1e5}) {
    for (int i = 0; i < 200000; ++i) {
      const double x = rng.uniform(-range, range);
      double s, c;
      hyperrl::vmath::sincos(x, s, c);
      worst = std::max({worst, ulps(s, std::sin(x)), ulps(c, std::cos(x))});
    }
  }
  CHECK(worst <= 2.0);
  // quadrant boundaries and exact values
  for (double x : {0.0, M_PI / 4, M_PI / 2, M_PI, 1.5 * M_PI, -M_PI / 2, -M_PI, 2 * M_PI}) {
    double s, c;
    hyperrl::vmath::sincos(x, s, c);
    CHECK(std::fabs(s - std::sin(x)) <= 2.3e-16);
    CHECK(std::fabs(c - std::cos(x)) <= 2.3e-16);
  }
  double s, c;
  hyperrl::vmath::sincos(0.0, s, c);
  CHECK(s == 0.0);
  CHECK(c == 1.0);
  for (double x : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    hyperrl::vmath::sincos(x, s, c);
    CHECK(std::isnan(s));
    CHECK(std::isnan(c));
  }
}
