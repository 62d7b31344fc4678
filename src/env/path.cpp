// Motion-primitive trims, closed-form helix segments and the lemniscate-like path generator
// (docs/model.md §4).
#include "hyperrl/env/path.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "hyperrl/core/error.h"

namespace hyperrl::env {
namespace {
constexpr double kPi = 3.141592653589793;

std::vector<double> sorted_with_zero(std::vector<double> v) {
  v.push_back(0.0);
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}
}  // namespace

PrimitiveTable::PrimitiveTable(const sim::Aircraft& ac, const PathConfig& cfg)
    : airspeed_(cfg.airspeed_mps) {
  // the κ×γ grid (with κ = 0 and γ = 0 added), each trim continued from its neighbour
  const std::vector<double> kappas = sorted_with_zero(cfg.kappa_set);
  const std::vector<double> gammas = sorted_with_zero(cfg.gamma_set);
  std::vector<sim::TrimResult> grid = sim::solve_trim_grid(ac, cfg.airspeed_mps, kappas, gammas);
  for (std::size_t i = 0; i < kappas.size(); ++i)
    for (std::size_t j = 0; j < gammas.size(); ++j) {
      Primitive p;
      p.kappa = kappas[i];
      p.gamma = gammas[j];
      p.trim = grid[i * gammas.size() + j];
      prims_.push_back(p);
    }
  straight_ = find(0.0, 0.0);
}

int PrimitiveTable::find(double kappa, double gamma) const {
  for (std::size_t i = 0; i < prims_.size(); ++i)
    if (std::fabs(prims_[i].kappa - kappa) < 1e-12 && std::fabs(prims_[i].gamma - gamma) < 1e-12)
      return static_cast<int>(i);
  return -1;
}

PathPoint evaluate(const Segment& seg, double V, double tau) {
  PathPoint q;
  const double s = tau - seg.t0_s;
  const double cg = std::cos(seg.gamma), sg = std::sin(seg.gamma);
  const double Vh = V * cg;
  const double chi = seg.chi0_rad + seg.kappa * Vh * s;
  const double c0 = std::cos(seg.chi0_rad), s0 = std::sin(seg.chi0_rad);
  const double c = std::cos(chi), sn = std::sin(chi);
  if (seg.kappa != 0.0) {
    q.p[0] = seg.p0[0] + (sn - s0) / seg.kappa;
    q.p[1] = seg.p0[1] - (c - c0) / seg.kappa;
  } else {
    q.p[0] = seg.p0[0] + Vh * s * c0;
    q.p[1] = seg.p0[1] + Vh * s * s0;
  }
  q.p[2] = seg.p0[2] - V * sg * s;
  q.chi = chi;
  q.tangent[0] = cg * c;
  q.tangent[1] = cg * sn;
  q.tangent[2] = -sg;
  return q;
}

Path generate_path(const PathConfig& cfg, const PrimitiveTable& prims, double min_duration_s,
                   double chi0, const double p0[3], Rng& rng) {
  const double V = prims.airspeed();
  Path path;
  double t = 0.0, chi = chi0;
  double p[3] = {p0[0], p0[1], p0[2]};
  // turn directions: alternate from a random first sign, or draw κ freely
  // fixed-size scratch: a reset inside step() allocates nothing
  constexpr std::size_t kMaxSet = 64;
  double pos[kMaxSet], neg[kMaxSet], all[kMaxSet], ok[kMaxSet];
  std::size_t n_pos = 0, n_neg = 0, n_all = 0;
  for (double k : cfg.kappa_set) {
    if (n_all == kMaxSet) break;
    all[n_all++] = k;
    if (k > 0)
      pos[n_pos++] = k;
    else
      neg[n_neg++] = k;
  }
  double sign = rng.uniform() < 0.5 ? -1.0 : 1.0;
  if (n_pos == 0) sign = -1.0;
  if (n_neg == 0) sign = 1.0;

  auto push = [&](double kappa, double gamma, double duration) {
    Segment s;
    s.t0_s = t;
    s.duration_s = duration;
    for (int k = 0; k < 3; ++k) s.p0[k] = p[k];
    s.chi0_rad = chi;
    s.kappa = kappa;
    s.gamma = gamma;
    s.prim = prims.find(kappa, gamma);
    if (s.prim < 0) {
      std::ostringstream m;
      m << "path generator: no trim for primitive (kappa " << kappa << ", gamma " << gamma << ")";
      throw Error(m.str());
    }
    const PathPoint e = evaluate(s, V, t + duration);
    for (int k = 0; k < 3; ++k) p[k] = e.p[k];
    chi = e.chi;
    t += duration;
    path.seg[path.count++] = s;
  };

  bool straight = true;
  while (path.count < kMaxSegments && t < min_duration_s) {
    if (straight) {
      push(0.0, 0.0, rng.uniform(cfg.straight_min_s, cfg.straight_max_s));
    } else {
      // curvature: the sign alternates (or is free), the magnitude uniform among the set's values
      const double* side = cfg.alternate_turns ? (sign > 0 ? pos : neg) : all;
      const std::size_t n_side = cfg.alternate_turns ? (sign > 0 ? n_pos : n_neg) : n_all;
      const double kappa = side[rng.below(n_side)];
      if (cfg.alternate_turns) sign = -sign;
      const double angle = rng.uniform(cfg.turn_min_deg, cfg.turn_max_deg) * kPi / 180.0;
      // flight-path angle: uniform among those ending inside the altitude band
      std::size_t n_ok = 0;
      for (double g : cfg.gamma_set) {
        const double dur = angle / (std::fabs(kappa) * V * std::cos(g));
        const double h_end = -p[2] + V * std::sin(g) * dur;
        if (n_ok < kMaxSet && h_end >= cfg.altitude_min_m && h_end <= cfg.altitude_max_m)
          ok[n_ok++] = g;
      }
      if (n_ok == 0) ok[n_ok++] = 0.0;
      const double gamma = ok[rng.below(n_ok)];
      push(kappa, gamma, angle / (std::fabs(kappa) * V * std::cos(gamma)));
    }
    straight = !straight;
  }
  // the last segment never ends: the path outlasts any episode
  path.seg[path.count - 1].duration_s = 1e12;
  return path;
}

int find_segment(const Path& path, double tau, int hint) {
  int i = hint < 0 ? 0 : hint;
  while (i + 1 < path.count && tau >= path.seg[i].t0_s + path.seg[i].duration_s) ++i;
  while (i > 0 && tau < path.seg[i].t0_s) --i;
  return i;
}

}  // namespace hyperrl::env
