// Crossed (seeds × episodes) percentile bootstrap, paired differences and claim verdicts.
#include "hyperrl/eval/stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "hyperrl/core/error.h"

namespace hyperrl::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// splitmix64: a fixed, portable stream (std:: distributions differ between libraries).
struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::size_t index(std::size_t n) {  // uniform in [0, n) (multiply-high)
    return static_cast<std::size_t>((static_cast<unsigned __int128>(next()) * n) >> 64);
  }
};

void draw(Rng& r, std::size_t n, bool resample, std::vector<std::size_t>& idx) {
  idx.resize(n);
  for (std::size_t i = 0; i < n; ++i) idx[i] = resample ? r.index(n) : i;
}

void identity(std::size_t n, std::vector<std::size_t>& idx) {
  idx.resize(n);
  for (std::size_t i = 0; i < n; ++i) idx[i] = i;
}

void gather(const Grid& g, const std::vector<std::size_t>& rows,
            const std::vector<std::size_t>& cols, std::vector<double>& out) {
  out.clear();
  for (std::size_t s : rows)
    for (std::size_t k : cols) out.push_back(g.at(s, k));
}

/// Type-7 quantile of sorted-or-not values (reorders them).
double quantile(std::vector<double>& v, double q) {
  if (v.empty()) return kNaN;
  const double h = (static_cast<double>(v.size()) - 1.0) * q;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(lo), v.end());
  const double a = v[lo];
  if (lo + 1 >= v.size()) return a;
  const double b = *std::min_element(v.begin() + static_cast<std::ptrdiff_t>(lo) + 1, v.end());
  return a + (h - static_cast<double>(lo)) * (b - a);
}

Estimate interval(double value, std::vector<double>& reps, double level) {
  if (!std::isfinite(value)) return {kNaN, kNaN, kNaN};
  reps.erase(std::remove_if(reps.begin(), reps.end(), [](double x) { return !std::isfinite(x); }),
             reps.end());
  if (reps.empty()) return {value, kNaN, kNaN};
  const double a = (1.0 - level) / 2.0;
  std::vector<double> r2 = reps;
  const double lo = quantile(reps, a), hi = quantile(r2, 1.0 - a);
  return {value, lo, hi};
}

void check(const BootstrapOptions& o) {
  if (o.resamples < 1) throw Error("bootstrap: resamples must be >= 1");
  if (!(o.level > 0.0 && o.level < 1.0)) throw Error("bootstrap: level must be in (0, 1)");
}

}  // namespace

bool Estimate::excludes_zero() const {
  return std::isfinite(lo) && std::isfinite(hi) && (lo > 0.0 || hi < 0.0);
}

double Statistic::operator()(std::vector<double>& values) const {
  const std::size_t n = values.size();
  if (n == 0) return kNaN;
  switch (kind) {
    case StatKind::mean: {
      double s = 0.0;
      for (double x : values) s += x;
      return s / static_cast<double>(n);
    }
    case StatKind::sd: {
      if (n < 2) return kNaN;
      double m = 0.0;
      for (double x : values) m += x;
      m /= static_cast<double>(n);
      double ss = 0.0;
      for (double x : values) ss += (x - m) * (x - m);
      return std::sqrt(ss / static_cast<double>(n - 1));
    }
    case StatKind::quantile:
      return quantile(values, q);
  }
  return kNaN;
}

std::vector<Estimate> bootstrap(const Grid& x, const std::vector<Statistic>& fs,
                                const BootstrapOptions& o) {
  check(o);
  std::vector<Estimate> out(fs.size(), Estimate{kNaN, kNaN, kNaN});
  if (x.empty()) return out;
  if (x.v.size() != x.seeds * x.episodes) throw Error("bootstrap: grid size mismatch");
  std::vector<std::size_t> rows, cols;
  std::vector<double> buf;
  identity(x.seeds, rows);
  identity(x.episodes, cols);
  std::vector<double> value(fs.size());
  for (std::size_t j = 0; j < fs.size(); ++j) {
    gather(x, rows, cols, buf);
    value[j] = fs[j](buf);
  }
  std::vector<std::vector<double>> reps(fs.size());
  Rng rng{o.seed};
  for (int b = 0; b < o.resamples; ++b) {
    draw(rng, x.seeds, o.resample_seeds, rows);
    draw(rng, x.episodes, true, cols);
    for (std::size_t j = 0; j < fs.size(); ++j) {
      gather(x, rows, cols, buf);
      reps[j].push_back(fs[j](buf));
    }
  }
  for (std::size_t j = 0; j < fs.size(); ++j) out[j] = interval(value[j], reps[j], o.level);
  return out;
}

Estimate bootstrap(const Grid& x, const Statistic& f, const BootstrapOptions& o) {
  return bootstrap(x, std::vector<Statistic>{f}, o)[0];
}

std::vector<Estimate> bootstrap_difference(const Grid& a, const Grid& b,
                                           const std::vector<Statistic>& fs, bool same_seeds,
                                           const BootstrapOptions& o) {
  check(o);
  std::vector<Estimate> out(fs.size(), Estimate{kNaN, kNaN, kNaN});
  if (a.empty() || b.empty()) return out;
  if (a.episodes != b.episodes)
    throw Error("bootstrap_difference: the grids hold different episode counts (" +
                std::to_string(a.episodes) + " and " + std::to_string(b.episodes) + ")");
  if (same_seeds && a.seeds != b.seeds)
    throw Error("bootstrap_difference: paired rows need the same seeds in both grids");
  std::vector<std::size_t> ra, rb, cols;
  std::vector<double> ba, bb;
  identity(a.seeds, ra);
  identity(b.seeds, rb);
  identity(a.episodes, cols);
  std::vector<double> value(fs.size());
  for (std::size_t j = 0; j < fs.size(); ++j) {
    gather(a, ra, cols, ba);
    gather(b, rb, cols, bb);
    value[j] = fs[j](ba) - fs[j](bb);
  }
  std::vector<std::vector<double>> reps(fs.size());
  Rng rng{o.seed};
  for (int r = 0; r < o.resamples; ++r) {
    draw(rng, a.seeds, o.resample_seeds, ra);
    if (same_seeds)
      rb = ra;
    else
      draw(rng, b.seeds, o.resample_seeds, rb);
    draw(rng, a.episodes, true, cols);
    for (std::size_t j = 0; j < fs.size(); ++j) {
      gather(a, ra, cols, ba);
      gather(b, rb, cols, bb);
      reps[j].push_back(fs[j](ba) - fs[j](bb));
    }
  }
  for (std::size_t j = 0; j < fs.size(); ++j) out[j] = interval(value[j], reps[j], o.level);
  return out;
}

Estimate bootstrap_difference(const Grid& a, const Grid& b, const Statistic& f, bool same_seeds,
                              const BootstrapOptions& o) {
  return bootstrap_difference(a, b, std::vector<Statistic>{f}, same_seeds, o)[0];
}

Verdict verdict(const Estimate& d, int predicted_sign) {
  if (!d.excludes_zero()) return Verdict::not_separable;
  const bool positive = d.lo > 0.0;
  return (positive == (predicted_sign > 0)) ? Verdict::reproduced : Verdict::refuted;
}

const char* verdict_name(Verdict v) {
  switch (v) {
    case Verdict::reproduced:
      return "reproduced";
    case Verdict::refuted:
      return "refuted";
    case Verdict::not_separable:
      return "not separable";
  }
  return "?";
}

std::int64_t seeds_to_separate(const Estimate& both, const Estimate& episodes_only,
                               std::size_t seeds_now) {
  const double d = both.value;
  const double h = (both.hi - both.lo) / 2.0, he = (episodes_only.hi - episodes_only.lo) / 2.0;
  if (!std::isfinite(d) || d == 0.0 || !std::isfinite(h) || !std::isfinite(he)) return -1;
  if (he * he >= d * d) return -1;
  const double seed_part = std::max(0.0, h * h - he * he);
  const double n = static_cast<double>(seeds_now) * seed_part / (d * d - he * he);
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(n)));
}

std::string format_estimate(const Estimate& e, int prec) {
  if (!std::isfinite(e.value)) return "–";
  char b[96];
  if (std::isfinite(e.lo) && std::isfinite(e.hi))
    std::snprintf(b, sizeof b, "%.*f [%.*f, %.*f]", prec, e.value, prec, e.lo, prec, e.hi);
  else
    std::snprintf(b, sizeof b, "%.*f", prec, e.value);
  return b;
}

}  // namespace hyperrl::eval
