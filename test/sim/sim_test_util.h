// Shared helpers of the sim tests: golden CSV reading and the aircraft files.
#pragma once

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "hyperrl/sim/aircraft.h"

namespace simtest {

inline std::string source_path(const std::string& rel) {
  return std::string(HYPERRL_SOURCE_DIR) + "/" + rel;
}

/// The surrogate and Aerosonde airframes, loaded once. cz150() is the surrogate report's model,
/// whose propeller has no braking floor (the goldens are of it): the file with brake_CDA = 0.
inline const hyperrl::sim::Aircraft& cz150() {
  static const hyperrl::sim::Aircraft ac = hyperrl::sim::load_aircraft(
      source_path("configs/aircraft/cz150_surrogate.yaml"), {"propulsion.brake_CDA=0"});
  return ac;
}
/// The surrogate file as shipped (with its thrust floor).
inline const hyperrl::sim::Aircraft& cz150_file() {
  static const hyperrl::sim::Aircraft ac =
      hyperrl::sim::load_aircraft(source_path("configs/aircraft/cz150_surrogate.yaml"));
  return ac;
}
inline const hyperrl::sim::Aircraft& aerosonde() {
  static const hyperrl::sim::Aircraft ac =
      hyperrl::sim::load_aircraft(source_path("configs/aircraft/aerosonde_mavsim.yaml"));
  return ac;
}

/// A CSV file as header + rows of strings.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    throw std::runtime_error("no column " + name);
  }
};

inline Csv read_csv(const std::string& rel) {
  std::ifstream f(source_path(rel));
  if (!f) throw std::runtime_error("cannot open " + rel);
  Csv csv;
  std::string line;
  bool first = true;
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (first)
      csv.header = cells, first = false;
    else
      csv.rows.push_back(cells);
  }
  return csv;
}

inline double num(const std::string& s) {
  if (s == "nan") return std::nan("");
  return std::stod(s);
}

/// cz150_vectors.csv as case -> quantity -> values.
using Vectors = std::map<std::string, std::map<std::string, std::vector<double>>>;
inline const Vectors& vectors() {
  static const Vectors v = [] {
    Vectors out;
    const Csv c = read_csv("test/data/sim/cz150_vectors.csv");
    for (const auto& r : c.rows) {
      auto& vec = out[r[0]][r[1]];
      const std::size_t i = std::stoul(r[2]);
      if (vec.size() <= i) vec.resize(i + 1);
      vec[i] = num(r[3]);
    }
    return out;
  }();
  return v;
}

/// |a - b| <= max(abs_tol, rel_tol * |b|)
inline bool close(double a, double b, double rel_tol, double abs_tol) {
  return std::abs(a - b) <= std::max(abs_tol, rel_tol * std::abs(b));
}

}  // namespace simtest
