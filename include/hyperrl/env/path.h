// Reference paths from motion primitives (docs/model.md §4; paper §III-E after Arifianto & Farhood
// 2015): the trim of every (κ, γ) primitive at V_nom, closed-form helix segments, and the seeded
// lemniscate-like generator (straights alternating with 180°–360° turns, continuous position and
// course). Frames: NED, z down; course χ is the direction of the inertial velocity, so a segment's
// heading reference is ψ_ref = χ_ref − (χ − ψ)_trim.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "hyperrl/core/rng.h"
#include "hyperrl/env/env_config.h"
#include "hyperrl/sim/aircraft.h"
#include "hyperrl/sim/trim.h"

namespace hyperrl::env {

/// One motion primitive and its trim.
struct Primitive {
  double kappa = 0;  // inverse horizontal radius, 1/m (0: straight)
  double gamma = 0;  // flight-path angle, rad
  sim::TrimResult trim;
};

/// The trims of every primitive a path can use: (0, 0) plus kappa_set × gamma_set, solved once per
/// environment construction and shared read-only by every row.
class PrimitiveTable {
 public:
  PrimitiveTable(const sim::Aircraft& ac, const PathConfig& cfg);
  /// Index of (κ, γ), or -1 when the table does not hold it.
  int find(double kappa, double gamma) const;
  int straight() const { return straight_; }
  int size() const { return static_cast<int>(prims_.size()); }
  const Primitive& operator[](int i) const { return prims_[static_cast<std::size_t>(i)]; }
  double airspeed() const { return airspeed_; }

 private:
  std::vector<Primitive> prims_;
  int straight_ = 0;
  double airspeed_ = 0;
};

/// One helix segment (a straight when κ = 0), parameterised by path time τ.
struct Segment {
  double t0_s = 0;           // path time at the start, s
  double duration_s = 0;     // length in path time, s (the last segment is open-ended)
  double p0[3] = {0, 0, 0};  // NED start point, m
  double chi0_rad = 0;       // course at the start, rad
  double kappa = 0;          // 1/m
  double gamma = 0;          // rad
  int32_t prim = 0;          // PrimitiveTable index
  int32_t unused = 0;
};

constexpr int kMaxSegments = 32;

/// A whole reference path (plain data, so a batch can hold one per row and checkpoint it).
struct Path {
  int32_t count = 0;
  int32_t unused = 0;
  Segment seg[kMaxSegments];
};

/// A sampled reference point.
struct PathPoint {
  double p[3] = {0, 0, 0};        // NED position, m
  double chi = 0;                 // course, rad (unwrapped)
  double tangent[3] = {0, 0, 0};  // unit tangent (direction of the reference velocity), -
};

/// Closed form on a segment: with s = τ − t0, V_h = V cos γ, χ = χ0 + κ V_h s;
/// x = x0 + (sin χ − sin χ0)/κ, y = y0 − (cos χ − cos χ0)/κ (κ ≠ 0), else straight; z = z0 − V sin
/// γ s.
PathPoint evaluate(const Segment& s, double V, double tau);

/// Samples a path that starts at `p0` with course `chi0` and lasts at least `min_duration_s` of
/// path time: straight (κ = γ = 0) segments of straight_min..max s alternating with turns of
/// turn_min..max deg, κ from kappa_set (signs alternating when alternate_turns), γ uniform among
/// the gamma_set values that keep the end altitude in [altitude_min, altitude_max]. The last
/// segment is made open-ended so the path always outlasts the episode.
Path generate_path(const PathConfig& cfg, const PrimitiveTable& prims, double min_duration_s,
                   double chi0, const double p0[3], Rng& rng);

/// Index of the segment holding τ, searching forward from `hint`.
int find_segment(const Path& path, double tau, int hint = 0);

}  // namespace hyperrl::env
