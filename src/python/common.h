// Helpers the Python module's files share (docs/python.md): overrides and configs from Python
// objects, episode records as dicts, protocol names, and numpy views of the env's buffers.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <string>
#include <vector>

#include "hyperrl/env/env_config.h"
#include "hyperrl/env/vec_env.h"

namespace hyperrl::python {

namespace py = pybind11;

/// --set style overrides from a dict {"env.noise.enabled": False} or a list ["key=value", ...];
/// a key without the env. prefix names the same key under env:. Python's True/False become YAML's.
std::vector<std::string> overrides_of(const py::object& o);

/// The env config of a file (None: the defaults; a file must have an env: section) with overrides.
env::EnvConfig env_config_of(const py::object& config, const py::object& overrides);

/// An ended episode as step() reports it, and back (the fields Table I and the CSV use).
py::dict episode_dict(const env::EpisodeInfo& e);
env::EpisodeInfo episode_of(const py::handle& h);

/// env::parse_protocol with ValueError (a bad name is the caller's value, not a runtime fault).
env::Protocol protocol_of(const std::string& name);

/// A numpy view of `n` rows of `dim` entries at `data`, kept alive by `base`.
template <typename T>
py::array view(T* data, py::ssize_t n, py::ssize_t dim, const py::handle& base) {
  if (dim == 0) return py::array_t<T>({n}, {static_cast<py::ssize_t>(sizeof(T))}, data, base);
  return py::array_t<T>(
      {n, dim}, {static_cast<py::ssize_t>(sizeof(T)) * dim, static_cast<py::ssize_t>(sizeof(T))},
      data, base);
}
/// The same for uint8 0/1 flags, as numpy bool.
inline py::array bool_view(uint8_t* data, py::ssize_t n, const py::handle& base) {
  return py::array(py::dtype("bool"), {n}, {static_cast<py::ssize_t>(1)}, data, base);
}

}  // namespace hyperrl::python
