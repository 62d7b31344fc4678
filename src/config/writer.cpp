// The config layer's output: the resolved config as YAML, with every double written as the shortest
// text that reads back to the same value.
#include <yaml-cpp/yaml.h>

#include <sstream>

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

}  // namespace hyperrl::config
