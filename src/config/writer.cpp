// The config layer's output: the resolved config as YAML, with every double written as the shortest
// text that reads back to the same value.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <sstream>
#include <vector>

#include "hyperrl/config/config.h"

namespace hyperrl::config {

class Writer final : public Visitor {
 public:
  Writer() { out_ << YAML::BeginMap; }
  std::string str() {
    out_ << YAML::EndMap;
    return std::string(out_.c_str()) + "\n";
  }
  void field(std::string_view k, bool& v, const Rule&) override { kv(k) << v; }
  void field(std::string_view k, int& v, const Rule&) override { kv(k) << v; }
  void field(std::string_view k, int64_t& v, const Rule&) override { kv(k) << v; }
  void field(std::string_view k, double& v, const Rule&) override { kv(k) << num(v); }
  void field(std::string_view k, std::string& v, const Rule&) override { kv(k) << v; }
  void field(std::string_view k, std::vector<double>& v, const Rule&) override {
    kv(k) << YAML::Flow << YAML::BeginSeq;
    for (double d : v) out_ << num(d);
    out_ << YAML::EndSeq;
  }
  void field(std::string_view k, std::vector<int>& v, const Rule&) override {
    kv(k) << YAML::Flow << v;
  }
  void field(std::string_view k, std::vector<std::string>& v, const Rule&) override {
    kv(k) << YAML::Flow << v;
  }
  void fail(std::string_view, const std::string&) override {}
  bool reading() const override { return false; }

 protected:
  bool begin_section(std::string_view k) override {
    kv(k) << YAML::BeginMap;
    return true;
  }
  void end_section() override { out_ << YAML::EndMap; }

 private:
  YAML::Emitter& kv(std::string_view k) {
    return out_ << YAML::Key << std::string(k) << YAML::Value;
  }
  // Shortest text that reads back to the same double.
  static std::string num(double v) {
    for (int prec = 6; prec <= 17; ++prec) {
      std::ostringstream s;
      s.precision(prec);
      s << v;
      if (std::stod(s.str()) == v) return s.str();
    }
    return std::to_string(v);
  }
  YAML::Emitter out_;
};

std::string write(const std::function<void(Visitor&)>& visit) {
  Writer w;
  visit(w);
  return w.str();
}

Difference first_difference(const std::string& a, const std::string& b) {
  // write()'s block style: one key per line, two spaces per level, lists in flow style
  std::istringstream ia(a), ib(b);
  std::vector<std::string> path;
  std::string la, lb;
  for (;;) {
    const bool more_a = static_cast<bool>(std::getline(ia, la));
    const bool more_b = static_cast<bool>(std::getline(ib, lb));
    if (!more_a && !more_b) return {};
    const std::string& line = more_a ? la : lb;
    const std::size_t indent = line.find_first_not_of(' ');
    const std::size_t colon = line.find(':');
    const std::size_t depth = indent == std::string::npos ? 0 : indent / 2;
    path.resize(std::min(path.size(), depth));
    const std::string key = colon == std::string::npos ? line.substr(std::min(indent, line.size()))
                                                       : line.substr(indent, colon - indent);
    if (more_a && more_b && la == lb) {
      path.push_back(key);
      continue;
    }
    std::string name;
    for (const auto& p : path) name += p + ".";
    name += key;
    auto value = [](bool more, const std::string& l) {
      if (!more) return std::string("(absent)");
      const std::size_t c = l.find(':');
      std::string v = c == std::string::npos ? l : l.substr(c + 1);
      v.erase(0, v.find_first_not_of(' '));
      return v.empty() ? std::string("(a section)") : v;
    };
    return {name, value(more_a, la), value(more_b, lb)};
  }
}

}  // namespace hyperrl::config
