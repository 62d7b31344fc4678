// The config layer's parts shared by config.cpp (errors, rules, Document) and reader.cpp (the
// validating Reader): the Document's parsed tree and the message helpers. Private to the library.
#pragma once

#include <yaml-cpp/yaml.h>

#include <map>
#include <string>
#include <vector>

#include "hyperrl/config/config.h"

namespace hyperrl::config {

struct Document::Impl {
  std::string file;
  YAML::Node root;
  std::map<std::string, std::string> overrides;  // dotted path -> "a.b=c" text
};

/// A number as a message shows it ("1.2", "1e-06").
std::string num_str(double v);
/// What is wrong with `v` under `r`'s bounds ("must be in (0, 1], got 1.2"), or "".
std::string check_number(const Rule& r, double v);
/// The strings of `v` separated by `sep`.
std::string join(const std::vector<std::string>& v, const char* sep);

}  // namespace hyperrl::config
