// Binding of the flight env's named row arrays into one aligned buffer.
#include "data.h"

#include <cstdlib>
#include <cstring>
#include <new>

namespace hyperrl::env::flight {

void FlightData::Free::operator()(char* p) const { std::free(p); }

namespace {

// One member of HYPERRL_FLIGHT_DATA into the buffer: take(element size) gives each array's start.
template <class Take, class T>
void bind_member(Take& take, T*& p) {
  p = static_cast<T*>(take(sizeof(T)));
}
template <class Take, class T, std::size_t N>
void bind_member(Take& take, T* (&p)[N]) {
  for (T*& q : p) bind_member(take, q);
}
template <class Take>
void bind_member(Take& take, RngLanes& r) {
  bind_member(take, r.s);
}
template <class Take>
void bind_member(Take& take, DrydenLanes& d) {
  bind_member(take, d.xu);
  bind_member(take, d.xv);
  bind_member(take, d.xw);
  bind_member(take, d.gust);
}

}  // namespace

template <class Take>
void FlightData::bind(Take&& take) {
#define HYPERRL_X(T, name, count, comment) bind_member(take, name);
  HYPERRL_FLIGHT_DATA(HYPERRL_X)
#undef HYPERRL_X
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
