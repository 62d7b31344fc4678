// Helpers the Python module's files share (common.h).
#include "common.h"

#include <cstring>
#include <type_traits>

#include "hyperrl/core/error.h"

namespace hyperrl::python {
namespace {

/// "key=value" with the key under env: ("noise.enabled" and "env.noise.enabled" name the same
/// key; an unknown one is then the config's error, never silently ignored).
std::string under_env(const std::string& assignment) {
  return assignment.rfind("env.", 0) == 0 ? assignment : "env." + assignment;
}

}  // namespace

/// --set style overrides from a dict {"env.noise.enabled": False} or a list ["key=value", ...].
/// Python's True/False become YAML's true/false.
std::vector<std::string> overrides_of(const py::object& o) {
  std::vector<std::string> out;
  if (o.is_none()) return out;
  if (py::isinstance<py::dict>(o)) {
    for (auto item : o.cast<py::dict>()) {
      const std::string key = py::str(item.first);
      const py::handle v = item.second;
      std::string value;
      if (py::isinstance<py::bool_>(v))
        value = v.cast<bool>() ? "true" : "false";
      else if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
        value = "[";
        for (auto x : v) value += (value.size() > 1 ? ", " : "") + std::string(py::str(x));
        value += "]";
      } else
        value = py::str(v);
      out.push_back(under_env(key + "=" + value));
    }
    return out;
  }
  for (auto x : o) out.push_back(under_env(py::str(x)));
  return out;
}

/// The env config of a file (None: the defaults) with overrides; the keys are the `env:` section's
/// ("env.reward.stall_margin_weight"), exactly as `--set` takes them.
env::EnvConfig env_config_of(const py::object& config, const py::object& overrides) {
  const std::string path = config.is_none() ? "" : std::string(py::str(config));
  return env::load_env_config(path, overrides_of(overrides), env::EnvSection::kRequired);
}

// The Python key of an episode field: its name, but "return" for ep_return.
const char* episode_key(const char* field) {
  return std::strcmp(field, "ep_return") == 0 ? "return" : field;
}

py::dict episode_dict(const env::EpisodeInfo& e) {
  py::dict d;
  env::each_episode_field(e, [&](const char* name, const auto& v) { d[episode_key(name)] = v; });
  return d;
}

/// The inverse of episode_dict: 'index', 'mpe' and 'maxpe' are needed (Table I and the
/// per-episode CSV use them); a field not given keeps its default (a diagnostic NaN), a cause
/// "time_limit" and an actuator "none".
env::EpisodeInfo episode_of(const py::handle& h) {
  const py::dict d = py::reinterpret_borrow<py::dict>(h);
  if (!d.contains("index") || !d.contains("mpe") || !d.contains("maxpe"))
    throw py::value_error(
        "an episode needs at least 'index', 'mpe' and 'maxpe' (as step() reports)");
  env::EpisodeInfo e;
  e.cause = "time_limit";
  e.actuator = "none";
  env::each_episode_field(e, [&](const char* name, auto& v) {
    const char* key = episode_key(name);
    if (d.contains(key)) v = d[key].template cast<std::decay_t<decltype(v)>>();
  });
  return e;
}

/// env::parse_protocol with ValueError (a bad name is the caller's value, not a runtime fault).
env::Protocol protocol_of(const std::string& name) {
  try {
    return env::parse_protocol(name);
  } catch (const Error& e) {
    throw py::value_error(e.what());
  }
}

}  // namespace hyperrl::python
