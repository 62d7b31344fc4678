// The stages of one flight-env step, each a function of (constants, rows, simulator, row range),
// in the order FlightVecEnv::step() calls them on its kLanes-aligned slices:
//   actuate → wind_ned → [sim step] → advance_disturbances → advance_reference →
//   sample_reference → reward → observe → finish
// Vector stages are branch-free `omp simd` loops (vmath.h); segment changes, failure events and
// episode ends are short scalar passes. Private to src/env.
#pragma once

#include <cstddef>
#include <string>

#include "data.h"
#include "hyperrl/sim/batch.h"
#include "model.h"

namespace hyperrl::env::flight {

// ---- actuation.cpp (docs/model.md §2 Actuators, failures and trim; §7 input terms) ------------
/// Copies the caller's actions [N, 4] of rows [b, min(e, N)), clips them, and writes the clipped
/// commands (here and sim.cmd), their control margins and the barrier + rate reward part.
void actuate(const FlightModel& m, FlightData& d, sim::BatchSim& sim, const float* actions,
             std::size_t b, std::size_t e);
/// Sets row i's failure inputs (stuck actuators) and d.lam from λ.
void set_failure(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t i,
                 const double lam[kLamDim]);

// ---- disturbances.cpp (docs/model.md §3 Atmosphere, Δ_C, delay and measurement noise) ---------
/// Wind of the coming step in NED: steady + R_Ib gust (gusts are body-axis).
void wind_ned(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t b,
              std::size_t e);
/// After the step: Dryden and the Δ_C walk advance by one step (fixed draws per row).
void advance_disturbances(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t b,
                          std::size_t e);
/// Starts row i's Dryden state, Δ_C walk and noise stream from the episode's seeds.
void start_disturbances(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t i,
                        uint64_t seed_dryden, uint64_t seed_dc, uint64_t seed_noise);

// ---- reference.cpp (docs/model.md §4 Paths and the virtual vehicle) ---------------------------
/// Copies segment s of row i's path and its trim into the row's reference arrays.
void load_segment(const FlightModel& m, FlightData& d, std::size_t i, int s);
/// τ advances at the virtual vehicle's rate (the aircraft's progress along the tangent, the
/// nominal clock, or a blend); rows whose τ left their segment load the next one.
void advance_reference(const FlightModel& m, FlightData& d, const sim::BatchSim& sim, std::size_t b,
                       std::size_t e);
/// The reference point, course and tangent at τ.
void sample_reference(const FlightModel& m, FlightData& d, std::size_t b, std::size_t e);

// ---- reward.cpp (docs/model.md §7 Reward) -----------------------------------------------------
/// Path error, along-track error, true course and the reward on the true state.
void reward(const FlightModel& m, FlightData& d, const sim::BatchSim& sim, std::size_t b,
            std::size_t e);

// ---- observe.cpp (docs/model.md §6 Observation; §3 measurement noise) -------------------------
/// Noisy measurements (the noise stream's 14 normals per row) and the 34-entry observation.
void observe(const FlightModel& m, FlightData& d, const sim::BatchSim& sim, std::size_t b,
             std::size_t e);
/// Copies row i's observation and λ into the caller's buffers (a flutter's λ at its centre λ̄ when
/// env.scenario.flutter.observed is "centre").
void write_row(const FlightModel& m, const FlightData& d, std::size_t i, const StepOutputs& out);

// ---- termination.cpp (docs/model.md §8 Termination and episode metrics) -----------------------
/// Rewards, done flags and outputs of rows [b, e); λ of the next step; ended rows report their
/// episode and reset.
void finish(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t b, std::size_t e,
            const StepOutputs& out);

// ---- reset.cpp (docs/model.md §5 Scenarios and episode sets) ----------------------------------
/// Starts row i's next episode of d.set (or parks it when the set is exhausted); writes its
/// observation.
void reset_row(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t i);
/// A row with nothing to run (padding, or an exhausted evaluation row): straight trim, no
/// disturbances, zero observation.
void park_row(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t i);

// ---- state_io.cpp -------------------------------------------------------------------------------
std::string save_state(const FlightModel& m, const FlightData& d, const sim::BatchSim& sim);
/// Restores what save_state() wrote (the same N and P), outputs recomputed.
void load_state(const FlightModel& m, FlightData& d, sim::BatchSim& sim, const std::string& blob);
RowSnapshot snapshot(const FlightModel& m, const FlightData& d, const sim::BatchSim& sim,
                     std::size_t i);

}  // namespace hyperrl::env::flight
