// core: the random generator (reference vectors, fixed draw counts) and the thread pool's slicing.
#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <numeric>
#include <vector>

#include "hyperrl/core/rng.h"
#include "hyperrl/core/thread_pool.h"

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
