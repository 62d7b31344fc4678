// Binding of the flight env's named row arrays into one aligned buffer.
#include "data.h"

#include <cstdlib>
#include <cstring>
#include <new>

namespace hyperrl::env::flight {

void FlightData::Free::operator()(char* p) const { std::free(p); }

template <class Take>
void FlightData::bind(Take&& take) {
  auto d = [&](double*& p) { p = static_cast<double*>(take(sizeof(double))); };
  auto u = [&](RngLanes& r) {
    for (uint64_t*& p : r.s) p = static_cast<uint64_t*>(take(sizeof(uint64_t)));
  };
  for (double*& p : act) d(p);
  for (double*& p : cmd) d(p);
  for (double*& p : margin) d(p);
  d(r_input);
  for (double*& p : lam) d(p);
  for (double*& p : wind_steady) d(p);
  d(dryden.xu);
  for (double*& p : dryden.xv) d(p);
  for (double*& p : dryden.xw) d(p);
  for (double*& p : dryden.gust) d(p);
  for (double*& p : dc_target) d(p);
  for (double*& p : dc_step) d(p);
  u(rng_dryden);
  u(rng_dc);
  for (double** p : {&tau, &seg_t0, &seg_end}) d(*p);
  for (double*& p : seg_p0) d(p);
  for (double** p : {&seg_chi0, &seg_sin0, &seg_cos0, &seg_kappa, &seg_inv_kappa, &seg_turn,
                     &seg_vh, &seg_vz, &seg_cos_gamma, &seg_sin_gamma, &ref_phi, &ref_theta})
    d(*p);
  for (double*& p : ref_omega) d(p);
  for (double*& p : ref_cmd) d(p);
  for (double*& p : ref_f) d(p);
  d(ref_chi_psi);
  for (double*& p : p_ref) d(p);
  d(chi_ref);
  for (double*& p : tangent) d(p);
  for (double** p : {&path_error, &e_along, &course, &reward}) d(*p);
  for (float*& p : obs) p = static_cast<float*>(take(sizeof(float)));
  d(va_meas);
  u(rng_noise);
}

FlightData::FlightData(std::size_t P) {
  // every array starts on a 64-byte boundary
  auto stride = [P](std::size_t elem) { return (P * elem + 63) / 64 * 64; };
  std::size_t total = 0;
  bind([&](std::size_t elem) -> void* {
    total += stride(elem);
    return nullptr;
  });
  buf_.reset(static_cast<char*>(std::aligned_alloc(64, total)));
  if (!buf_) throw std::bad_alloc();
  std::memset(buf_.get(), 0, total);
  size_ = total;
  std::size_t at = 0;
  bind([&](std::size_t elem) -> void* {
    void* p = buf_.get() + at;
    at += stride(elem);
    return p;
  });
  meta.assign(P, RowMeta{});
  paths.assign(P, Path{});
}

}  // namespace hyperrl::env::flight
