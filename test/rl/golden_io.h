// Reader for the golden files of tools/ppo_golden.py: one array per line, `name count v0 v1 ...`,
// values as C99 hex floats (exact).
#pragma once

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace hyperrl::test {

class Golden {
 public:
  explicit Golden(const std::string& file) {
    const std::string path = std::string(HYPERRL_SOURCE_DIR) + "/test/data/rl/" + file;
    std::ifstream in(path);
    if (!in) throw std::runtime_error("missing golden file " + path + " (run tools/ppo_golden.py)");
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ls(line);
      std::string name, v;
      size_t n = 0;
      ls >> name >> n;
      std::vector<double> vals;
      vals.reserve(n);
      while (ls >> v) vals.push_back(std::strtod(v.c_str(), nullptr));
      if (vals.size() != n) throw std::runtime_error(path + ": bad line for " + name);
      arrays_[name] = std::move(vals);
    }
  }
  const std::vector<double>& operator[](const std::string& name) const {
    auto it = arrays_.find(name);
    if (it == arrays_.end()) throw std::runtime_error("golden array missing: " + name);
    return it->second;
  }
  std::vector<float> f(const std::string& name) const {
    const auto& d = (*this)[name];
    return std::vector<float>(d.begin(), d.end());
  }
  double scalar(const std::string& name) const { return (*this)[name].at(0); }
  bool has(const std::string& name) const { return arrays_.count(name) > 0; }

 private:
  std::map<std::string, std::vector<double>> arrays_;
};

}  // namespace hyperrl::test
