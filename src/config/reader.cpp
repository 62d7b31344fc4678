// The config layer's Reader: reads a Document into a struct through its visit(), validating every
// field against its Rule and collecting every problem (with file, line, dotted key and value).
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "document_impl.h"
#include "hyperrl/config/config.h"

namespace hyperrl::config {

class Reader final : public Visitor {
 public:
  Reader(const Document& doc, bool strict) : doc_(*doc.impl_), strict_(strict) {
    frames_.push_back({doc_.root, "", {}, true});
  }

  void enter_root(const std::string& key) {
    if (key.empty()) return;
    const YAML::Node n = frames_.back().node[key];
    if (!n.IsDefined() || n.IsNull()) {
      frames_.push_back({YAML::Node(YAML::NodeType::Map), key, {}, false});
    } else if (!n.IsMap()) {
      add(key, where(n, key), "must be a mapping (a section)");
      frames_.push_back({YAML::Node(YAML::NodeType::Map), key, {}, false});
    } else {
      frames_.push_back({n, key, {}, true});
    }
    root_only_ = true;  // ignore sibling sections of other areas
  }

  void finish() {
    while (frames_.size() > 1) end_section();
    if (!root_only_) report_unknown(frames_.back());
    if (!problems_.empty()) throw ConfigError(problems_);
  }

  void field(std::string_view key, bool& v, const Rule& rule) override {
    scalar(key, rule, [&](const YAML::Node& n, const std::string& text) -> std::string {
      try {
        v = n.as<bool>();
        return "";
      } catch (const YAML::Exception&) {
        return "expected true or false, got '" + text + "'";
      }
    });
  }
  void field(std::string_view key, int& v, const Rule& rule) override {
    int64_t t = v;
    field(key, t, rule);
    if (t < INT32_MIN || t > INT32_MAX)  // reported, never dropped for the default
      fail(key, "must fit in a 32-bit integer, got " + std::to_string(t));
    else
      v = static_cast<int>(t);
  }
  void field(std::string_view key, int64_t& v, const Rule& rule) override {
    scalar(key, rule, [&](const YAML::Node& n, const std::string& text) -> std::string {
      int64_t t;
      try {
        t = n.as<int64_t>();
      } catch (const YAML::Exception&) {
        return "expected an integer, got '" + text + "'";
      }
      if (!decimal_integer(text)) return "expected a decimal integer, got '" + text + "'";
      if (std::string msg = check_number(rule, static_cast<double>(t)); !msg.empty()) return msg;
      v = t;
      return "";
    });
  }
  void field(std::string_view key, double& v, const Rule& rule) override {
    scalar(key, rule, [&](const YAML::Node& n, const std::string& text) -> std::string {
      double t;
      if (!parse_double(n, text, &t)) return "expected a number, got '" + text + "'";
      if (std::string msg = check_number(rule, t); !msg.empty()) return msg;
      v = t;
      return "";
    });
  }
  void field(std::string_view key, std::string& v, const Rule& rule) override {
    scalar(key, rule, [&](const YAML::Node& n, const std::string& text) -> std::string {
      (void)n;
      if (!rule.one_of.empty() &&
          std::find(rule.one_of.begin(), rule.one_of.end(), text) == rule.one_of.end()) {
        std::string msg = "must be one of " + join(rule.one_of, ", ") + "; got '" + text + "'";
        if (std::string s = did_you_mean(text, rule.one_of); !s.empty())
          msg += " (did you mean '" + s + "'?)";
        return msg;
      }
      if (rule.non_empty && text.empty()) return "must not be empty";
      v = text;
      return "";
    });
  }
  void field(std::string_view key, std::vector<double>& v, const Rule& rule) override {
    list<double>(key, v, rule, [&](const YAML::Node& n, const std::string& text, double* out) {
      if (!parse_double(n, text, out)) return "expected a number, got '" + text + "'";
      return check_number(rule, *out);
    });
  }
  void field(std::string_view key, std::vector<int>& v, const Rule& rule) override {
    list<int>(key, v, rule, [&](const YAML::Node& n, const std::string& text, int* out) {
      try {
        *out = n.as<int>();
      } catch (const YAML::Exception&) {
        return "expected an integer, got '" + text + "'";
      }
      if (!decimal_integer(text)) return "expected a decimal integer, got '" + text + "'";
      return check_number(rule, *out);
    });
  }
  void field(std::string_view key, std::vector<std::string>& v, const Rule& rule) override {
    list<std::string>(
        key, v, rule, [&](const YAML::Node&, const std::string& text, std::string* out) {
          if (!rule.one_of.empty() &&
              std::find(rule.one_of.begin(), rule.one_of.end(), text) == rule.one_of.end())
            return "must be one of " + join(rule.one_of, ", ") + "; got '" + text + "'";
          *out = text;
          return std::string();
        });
  }

  void fail(std::string_view key, const std::string& message) override {
    Frame& f = frames_.back();
    const YAML::Node n = f.node[std::string(key)];
    add(std::string(key), where(n.IsDefined() ? n : f.node, std::string(key)), message);
  }
  bool reading() const override { return true; }

  void moved(std::string_view key_sv, std::string_view to) override {
    const std::string key(key_sv);
    Frame& f = frames_.back();
    f.known.push_back(key);
    const YAML::Node n = f.node[key];
    if (n.IsDefined()) moved_[std::string(to)] = {n, dotted(key)};
  }

 protected:
  bool begin_section(std::string_view key_sv) override {
    const std::string key(key_sv);
    Frame& f = frames_.back();
    f.known.push_back(key);
    const YAML::Node n = lookup(f, key);
    if (!n.IsDefined() || n.IsNull()) {
      if (strict_ && f.present) add(key, where(f.node, ""), "missing section");
      frames_.push_back({YAML::Node(YAML::NodeType::Map), key, {}, false});
      return true;  // visit anyway so nested defaults stay and strict reports nothing twice
    }
    if (!n.IsMap()) {
      add(key, where(n, key), "must be a mapping (a section)");
      frames_.push_back({YAML::Node(YAML::NodeType::Map), key, {}, false});
      return true;
    }
    frames_.push_back({n, key, {}, true});
    return true;
  }
  void end_section() override {
    report_unknown(frames_.back());
    frames_.pop_back();
  }

 private:
  struct Frame {
    YAML::Node node;
    std::string key;
    std::vector<std::string> known;
    bool present;  // false for a section absent from the file (strict reports the section only)
  };

  /// The node of `key` in frame f, or the node a moved() key left for this path.
  YAML::Node lookup(const Frame& f, const std::string& key) {
    YAML::Node n = f.node[key];
    const auto it = moved_.find(dotted(key));
    if (it == moved_.end()) return n;
    if (n.IsDefined()) {
      add(key, where(n, key), "also set as " + it->second.from + " (its former name); keep one");
      return n;
    }
    return it->second.node;
  }

  std::string dotted(const std::string& key) const {
    std::string p;
    for (std::size_t i = 1; i < frames_.size(); ++i) p += frames_[i].key + ".";
    return p + key;
  }
  std::string where(const YAML::Node& n, const std::string& key) const {
    std::string path = dotted(key);
    if (const auto m = moved_.find(path); m != moved_.end() && !doc_.overrides.count(path))
      path = m->second.from;  // a value found under its former name
    if (auto it = doc_.overrides.find(path); it != doc_.overrides.end())
      return "--set " + it->second;
    const auto m = n.Mark();
    if (m.line < 0) return "";
    return "line " + std::to_string(m.line + 1);
  }
  void add(const std::string& key, std::string where, std::string message) {
    problems_.push_back({doc_.file, std::move(where), dotted(key), std::move(message)});
  }
  /// [+-]digits: yaml-cpp would also read 0x10 as 16 and 010 as 8, which a typo must not become.
  static bool decimal_integer(const std::string& text) {
    const std::size_t first = !text.empty() && (text[0] == '-' || text[0] == '+') ? 1 : 0;
    if (first == text.size()) return false;
    for (std::size_t i = first; i < text.size(); ++i)
      if (text[i] < '0' || text[i] > '9') return false;
    return text[first] != '0' || text.size() == first + 1;  // no leading zero (YAML 1.1 octal)
  }

  static bool parse_double(const YAML::Node& n, const std::string& text, double* out) {
    if (!n.IsScalar()) return false;
    // yaml-cpp accepts .inf/.nan; we also reject trailing garbage.
    try {
      *out = n.as<double>();
    } catch (const YAML::Exception&) {
      return false;
    }
    return !text.empty();
  }

  // The node of a field `key` of the current section, `key` marked known; undefined when absent
  // (then reported as missing when every field is required).
  YAML::Node field_node(const std::string& key) {
    Frame& f = frames_.back();
    f.known.push_back(key);
    const YAML::Node n = lookup(f, key);
    if (!n.IsDefined() && strict_ && f.present) add(key, where(f.node, ""), "missing (required)");
    return n;
  }

  template <class F>
  void scalar(std::string_view key_sv, const Rule&, F&& convert) {
    const std::string key(key_sv);
    const YAML::Node n = field_node(key);
    if (!n.IsDefined()) return;
    if (!n.IsScalar()) {
      add(key, where(n, key),
          n.IsNull()
              ? "missing value (null)"
              : "expected a single value, got a " + std::string(n.IsMap() ? "mapping" : "list"));
      return;
    }
    const std::string text = n.Scalar();
    if (std::string msg = convert(n, text); !msg.empty()) add(key, where(n, key), msg);
  }

  template <class T, class F>
  void list(std::string_view key_sv, std::vector<T>& v, const Rule& rule, F&& convert) {
    const std::string key(key_sv);
    const YAML::Node n = field_node(key);
    if (!n.IsDefined()) return;
    if (!n.IsSequence()) {
      add(key, where(n, key),
          "expected a list, got '" + (n.IsScalar() ? n.Scalar() : std::string("a mapping")) + "'");
      return;
    }
    if (rule.max_size && n.size() > *rule.max_size) {  // before anything per entry
      add(key, where(n, key),
          "must have at most " + std::to_string(*rule.max_size) + " entries, got " +
              std::to_string(n.size()));
      return;
    }
    std::vector<T> out(n.size());
    bool ok = true;
    for (std::size_t i = 0; i < n.size(); ++i) {
      const YAML::Node e = n[i];
      const std::string text = e.IsScalar() ? e.Scalar() : std::string("<not a value>");
      std::string msg = e.IsScalar() ? convert(e, text, &out[i]) : "expected a value";
      if (!msg.empty()) {
        add(key + "[" + std::to_string(i) + "]", where(e, key), msg);
        ok = false;
      }
    }
    if (rule.size && n.size() != *rule.size) {
      add(key, where(n, key),
          "must have " + std::to_string(*rule.size) + " entries, got " + std::to_string(n.size()));
      ok = false;
    }
    if (rule.non_empty && n.size() == 0) {
      add(key, where(n, key), "must not be empty");
      ok = false;
    }
    if (ok) v = std::move(out);
  }

  void report_unknown(const Frame& f) {
    if (!f.present || !f.node.IsMap()) return;
    for (const auto& kv : f.node) {
      const std::string k = kv.first.as<std::string>();
      if (std::find(f.known.begin(), f.known.end(), k) != f.known.end()) continue;
      std::string msg = "unknown key";
      if (std::string s = did_you_mean(k, f.known); !s.empty())
        msg += "; did you mean '" + s + "'?";
      std::string path;
      for (std::size_t i = 1; i < frames_.size(); ++i) path += frames_[i].key + ".";
      std::string w;
      if (auto it = doc_.overrides.find(path + k); it != doc_.overrides.end())
        w = "--set " + it->second;
      else
        w = "line " + std::to_string(kv.first.Mark().line + 1);
      problems_.push_back({doc_.file, w, path + k, msg});
    }
  }

  struct Moved {
    YAML::Node node;
    std::string from;  // the dotted path it was found at
  };

  const Document::Impl& doc_;
  bool strict_;
  bool root_only_ = false;
  std::vector<Frame> frames_;
  std::map<std::string, Moved> moved_;  // by the dotted path it now has
  std::vector<Problem> problems_;
};

void read(const Document& doc, const std::string& root_key, bool strict,
          const std::function<void(Visitor&)>& visit) {
  Reader r(doc, strict);
  r.enter_root(root_key);
  visit(r);
  r.finish();
}

}  // namespace hyperrl::config
