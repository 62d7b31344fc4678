// Checkpoint bytes of the flight env and row snapshots for traces. A saved state is the row buffer,
// the per-row records and paths, and the simulator's state and inputs; the simulator's outputs are
// recomputed on load, so a restored env continues bit-exactly.
#include <cmath>
#include <cstring>
#include <string_view>

#include "hyperrl/core/archive.h"
#include "hyperrl/core/error.h"
#include "stages.h"

namespace hyperrl::env::flight {
namespace {

template <class T>
void put(std::string& s, const T* p, std::size_t n) {
  s.append(reinterpret_cast<const char*>(p), n * sizeof(T));
}
template <class T>
void get(std::string_view s, std::size_t& at, T* p, std::size_t n) {
  const std::size_t bytes = n * sizeof(T);
  if (at + bytes > s.size()) throw CheckpointError("FlightVecEnv::load_state: truncated state");
  std::memcpy(static_cast<void*>(p), s.data() + at, bytes);
  at += bytes;
}
// "HYPERNV7": named row arrays in one buffer, the episode's path errors as PathErrorStats, the
// episode's flight diagnostics with the commands' smoothness sums, its upset and recovery, and a
// CRC-32 of everything before it (a damaged state is refused, never loaded)
constexpr uint64_t kStateMagic = 0x48595045524E5637ULL;

}  // namespace

std::string save_state(const FlightModel& m, const FlightData& d, const sim::BatchSim& sim) {
  std::string s;
  const uint64_t head[4] = {kStateMagic, m.N, m.P, d.size_bytes()};
  put(s, head, 4);
  const int64_t set[4] = {static_cast<int64_t>(d.set.protocol), static_cast<int64_t>(d.set.seed),
                          d.set.first, d.set.count};
  put(s, set, 4);
  put(s, d.bytes(), d.size_bytes());
  put(s, d.meta.data(), m.P);
  put(s, d.paths.data(), m.P);
  const std::string simst = sim.save_state();
  const uint64_t n = simst.size();
  put(s, &n, 1);
  s += simst;
  const uint32_t crc = crc32(s);
  put(s, &crc, 1);
  return s;
}

void load_state(const FlightModel& m, FlightData& d, sim::BatchSim& sim, const std::string& state) {
  std::size_t at = 0;
  uint64_t head[4];
  get(state, at, head, 4);
  if ((head[0] >> 8) == (kStateMagic >> 8) && head[0] != kStateMagic)
    throw CheckpointError("FlightVecEnv::load_state: the state was written in format V" +
                          std::string(1, static_cast<char>(head[0] & 0xFF)) +
                          " by another hyperrl version (this one reads V" +
                          std::string(1, static_cast<char>(kStateMagic & 0xFF)) + ")");
  if (head[0] != kStateMagic || head[1] != m.N || head[2] != m.P || head[3] != d.size_bytes())
    throw CheckpointError("FlightVecEnv::load_state: state is for a different environment (rows " +
                          std::to_string(head[1]) + ", expected " + std::to_string(m.N) + ")");
  uint32_t crc = 0;
  if (state.size() < at + sizeof crc)
    throw CheckpointError("FlightVecEnv::load_state: truncated state");
  std::memcpy(&crc, state.data() + state.size() - sizeof crc, sizeof crc);
  const std::string_view blob = std::string_view(state).substr(0, state.size() - sizeof crc);
  if (crc32(blob) != crc)
    throw CheckpointError("FlightVecEnv::load_state: the state is damaged (CRC-32 mismatch)");
  int64_t set[4];
  get(blob, at, set, 4);
  // the share of a larger batch (row_base, world_rows) is this env's, not the state's
  d.set = EpisodeSet{static_cast<Protocol>(set[0]), static_cast<uint64_t>(set[1]), set[2], set[3]}
              .shard(d.set.row_base, d.set.world_rows);
  get(blob, at, d.bytes(), d.size_bytes());
  get(blob, at, d.meta.data(), m.P);
  get(blob, at, d.paths.data(), m.P);
  uint64_t n = 0;
  get(blob, at, &n, 1);
  if (at + n != blob.size()) throw CheckpointError("FlightVecEnv::load_state: bad simulator state");
  sim.load_state(std::string(blob.substr(at, n)));
  // outputs depend on state and held inputs only: recompute them row by row as after a reset
  sim.update_row_outputs(0, m.P);
  std::fill(d.has_pending.begin(), d.has_pending.end(), 0);
}

RowSnapshot snapshot(const FlightModel& m, const FlightData& d, const sim::BatchSim& sim,
                     std::size_t i) {
  RowSnapshot s;
  const RowMeta& r = d.meta[i];
  s.active = r.active != 0;
  s.episode = r.index;
  s.step = r.step;
  s.time_s = static_cast<double>(r.step) * m.cfg.dt;
  s.tau_s = d.tau[i];
  s.x = sim.state(i);
  for (int j = 0; j < 4; ++j) {
    s.cmd[j] = d.cmd[j][i];
    s.cmd_ref[j] = d.ref_cmd[j][i];
  }
  s.airspeed = sim.airspeed[i];
  s.alpha = sim.alpha[i];
  s.beta = sim.beta[i];
  for (int j = 0; j < 3; ++j) {
    s.f_body[j] = sim.f_body[j][i];
    s.v_ned[j] = sim.v_ned[j][i];
    s.p_ref[j] = d.p_ref[j][i];
    s.wind_steady[j] = d.wind_steady[j][i];
    s.gust_body[j] = d.dryden.gust[j][i];
    s.omega_ref[j] = d.ref_omega[j][i];
  }
  s.chi = std::atan2(s.v_ned[1], s.v_ned[0]);
  s.chi_ref = d.chi_ref[i];
  s.psi_ref = s.chi_ref - d.ref_chi_psi[i];
  s.phi_ref = d.ref_phi[i];
  s.theta_ref = d.ref_theta[i];
  s.kappa = d.seg_kappa[i];
  s.gamma = std::atan2(d.seg_sin_gamma[i], d.seg_cos_gamma[i]);
  s.segment = r.seg;
  s.path_error = d.path_error[i];
  s.e_along = d.e_along[i];
  for (int j = 0; j < kLamDim; ++j) s.lam[j] = d.lam[j][i];
  for (int j = 0; j < 6; ++j) s.delta_C[j] = sim.delta_C[j][i];
  s.delay = r.delay;
  s.reward = d.reward[i];
  for (int j = 0; j < kObsDim; ++j) s.obs[j] = d.obs[j][i];
  return s;
}

}  // namespace hyperrl::env::flight
