// The config layer: YAML parsing (yaml-cpp), --set overrides and validation (output: writer.cpp).
#include "hyperrl/config/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace hyperrl::config {

// ---------------------------------------------------------------------------------------------
// Errors and rules

static std::string format_problems(const std::vector<Problem>& problems) {
  std::ostringstream out;
  const std::string file = problems.empty() ? std::string("<config>") : problems.front().file;
  out << file << ": " << problems.size() << (problems.size() == 1 ? " problem" : " problems");
  constexpr std::size_t kShown = 50;  // a file of 400,000 unknown keys must not print 16 MB
  for (std::size_t i = 0; i < problems.size(); ++i) {
    const Problem& p = problems[i];
    if (i == kShown) {
      out << "\n  ... and " << problems.size() - kShown << " more";
      break;
    }
    out << "\n  ";
    if (p.path.empty())
      out << (p.where.empty() ? std::string("file") : p.where);
    else
      out << p.path << (p.where.empty() ? "" : " (" + p.where + ")");
    if (p.file != file) out << " [" << p.file << "]";
    out << ": " << p.message;
  }
  return out.str();
}

ConfigError::ConfigError(std::vector<Problem> problems)
    : Error(format_problems(problems)), problems_(std::move(problems)) {}

Rule range(double lo, double hi) {
  Rule r;
  r.lo = lo;
  r.hi = hi;
  return r;
}
Rule open_closed(double lo, double hi) {
  Rule r = range(lo, hi);
  r.lo_open = true;
  return r;
}
Rule positive() {
  Rule r;
  r.lo = 0.0;
  r.lo_open = true;
  return r;
}
Rule non_negative() {
  Rule r;
  r.lo = 0.0;
  return r;
}
Rule at_least(double lo) {
  Rule r;
  r.lo = lo;
  return r;
}
Rule one_of(std::vector<std::string> allowed) {
  Rule r;
  r.one_of = std::move(allowed);
  return r;
}
Rule list_size(std::size_t n) {
  Rule r;
  r.size = n;
  return r;
}
Rule non_empty() {
  Rule r;
  r.non_empty = true;
  return r;
}

static std::string num_str(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

// "must be in (0, 1], got 1.2" or "" when the value passes.
static std::string check_number(const Rule& r, double v) {
  if (!std::isfinite(v)) return "must be a finite number, got " + num_str(v);
  const bool lo_bad = r.lo && (r.lo_open ? !(v > *r.lo) : !(v >= *r.lo));
  const bool hi_bad = r.hi && (r.hi_open ? !(v < *r.hi) : !(v <= *r.hi));
  if (!lo_bad && !hi_bad) return "";
  if (r.lo && r.hi)
    return "must be in " + std::string(r.lo_open ? "(" : "[") + num_str(*r.lo) + ", " +
           num_str(*r.hi) + (r.hi_open ? ")" : "]") + ", got " + num_str(v);
  if (r.lo)
    return std::string("must be ") + (r.lo_open ? "> " : ">= ") + num_str(*r.lo) + ", got " +
           num_str(v);
  return std::string("must be ") + (r.hi_open ? "< " : "<= ") + num_str(*r.hi) + ", got " +
         num_str(v);
}

static std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? sep : "") + v[i];
  return out;
}

static std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string did_you_mean(const std::string& key, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = static_cast<std::size_t>(-1);
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(key, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  const std::size_t limit = std::max<std::size_t>(2, key.size() / 3);
  return best_d <= limit ? best : "";
}

// ---------------------------------------------------------------------------------------------
// Document

struct Document::Impl {
  std::string file;
  YAML::Node root;
  std::map<std::string, std::string> overrides;  // dotted path -> "a.b=c" text
};

Document::Document(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Document::Document(Document&&) noexcept = default;
Document& Document::operator=(Document&&) noexcept = default;
Document::~Document() = default;

const std::string& Document::file() const { return impl_->file; }

namespace {

/// The most YAML nodes a document may expand to, an alias counted at every use: a real config has
/// a few hundred, and a few nested aliases ("billion laughs") otherwise expand to billions, which
/// every reader of the tree would then walk.
constexpr int64_t kMaxExpandedNodes = 100000;

/// Counts `n`'s expanded nodes into `count`; throws once there are more than kMaxExpandedNodes.
void bound_expansion(const YAML::Node& n, const std::string& name, const std::string& where,
                     int64_t& count) {
  if (++count > kMaxExpandedNodes)
    throw ConfigError({{name, where, "",
                        "expands to more than " + std::to_string(kMaxExpandedNodes) +
                            " YAML nodes (aliases counted at every use): not a config file"}});
  if (n.IsMap()) {
    for (const auto& kv : n) {
      bound_expansion(kv.first, name, where, count);
      bound_expansion(kv.second, name, where, count);
    }
  } else if (n.IsSequence()) {
    for (const auto& x : n) bound_expansion(x, name, where, count);
  }
}

/// Every mapping key that appears twice (yaml-cpp keeps the first and drops the rest silently).
void find_duplicate_keys(const YAML::Node& n, const std::string& name, const std::string& path,
                         std::vector<Problem>& out) {
  if (n.IsMap()) {
    std::map<std::string, int> seen;  // key -> line of its first occurrence
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) {  // "? [a, b]": a complex key no section of ours can hold
        out.push_back({name, "line " + std::to_string(kv.first.Mark().line + 1),
                       path.empty() ? "<top level>" : path, "a key must be a plain name"});
        continue;
      }
      const std::string key = kv.first.Scalar();
      const std::string dotted = path.empty() ? key : path + "." + key;
      const int line = kv.first.Mark().line + 1;
      const auto [it, fresh] = seen.emplace(key, line);
      if (!fresh)
        out.push_back({name, "line " + std::to_string(line), dotted,
                       "duplicate key (first at line " + std::to_string(it->second) + ")"});
      find_duplicate_keys(kv.second, name, dotted, out);
    }
  } else if (n.IsSequence()) {
    for (const auto& x : n) find_duplicate_keys(x, name, path, out);
  }
}

}  // namespace

Document Document::parse(const std::string& text, const std::string& name) {
  auto impl = std::make_unique<Impl>();
  impl->file = name;
  try {
    impl->root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(
        {{name, "line " + std::to_string(e.mark.line + 1), "", "YAML syntax error: " + e.msg}});
  }
  if (!impl->root.IsDefined() || impl->root.IsNull()) impl->root = YAML::Node(YAML::NodeType::Map);
  if (!impl->root.IsMap())
    throw ConfigError({{name, "line 1", "", "the top level must be a mapping of sections"}});
  int64_t nodes = 0;
  bound_expansion(impl->root, name, "", nodes);
  std::vector<Problem> dups;
  find_duplicate_keys(impl->root, name, "", dups);
  if (!dups.empty()) throw ConfigError(dups);
  return Document(std::move(impl));
}

Document Document::load_file(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    throw ConfigError({{path, "", "", "not a regular file (a folder or a device?)"}});
  if (std::filesystem::exists(status) && std::filesystem::file_size(path, ec) > (16u << 20))
    throw ConfigError({{path, "", "", "larger than 16 MiB: not a config file"}});
  std::ifstream in(path);
  if (!in) throw ConfigError({{path, "", "", "cannot open the file"}});
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path);
}

void Document::set(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError({{impl_->file, "--set " + assignment, "", "expected --set key.path=value"}});
  const std::string path = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  std::vector<std::string> keys;
  std::stringstream ss(path);
  for (std::string k; std::getline(ss, k, '.');) {
    if (k.empty())
      throw ConfigError({{impl_->file, "--set " + assignment, path, "empty key in dotted path"}});
    keys.push_back(k);
  }
  YAML::Node value;
  try {
    value = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError({{impl_->file, "--set " + assignment, path, "cannot parse value: " + e.msg}});
  }
  int64_t nodes = 0;
  bound_expansion(value, impl_->file, "--set " + path, nodes);
  // Walk (creating maps as needed) and assign. yaml-cpp nodes are handles, so assign via parent.
  std::vector<YAML::Node> chain{impl_->root};
  for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
    YAML::Node parent = chain.back();
    YAML::Node child = parent[keys[i]];
    if (!child.IsDefined() || child.IsNull()) {
      parent[keys[i]] = YAML::Node(YAML::NodeType::Map);
      child = parent[keys[i]];
    } else if (!child.IsMap()) {
      throw ConfigError(
          {{impl_->file, "--set " + assignment, path, "'" + keys[i] + "' is not a section"}});
    }
    chain.push_back(child);
  }
  chain.back()[keys.back()] = value;
  impl_->overrides[path] = assignment;
}

std::string Document::top_level_string(const std::string& key) const {
  const YAML::Node& root = impl_->root;
  const YAML::Node n = root[key];
  if (n.IsDefined() && n.IsScalar()) return n.as<std::string>();
  return "";
}

std::vector<std::string> Document::top_level_keys() const {
  std::vector<std::string> keys;
  if (impl_->root.IsMap())
    for (const auto& kv : impl_->root) keys.push_back(kv.first.as<std::string>());
  return keys;
}

// ---------------------------------------------------------------------------------------------
// Reader: validates while reading; collects every problem.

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

  template <class F>
  void scalar(std::string_view key_sv, const Rule&, F&& convert) {
    const std::string key(key_sv);
    Frame& f = frames_.back();
    f.known.push_back(key);
    const YAML::Node n = lookup(f, key);
    if (!n.IsDefined()) {
      if (strict_ && f.present) add(key, where(f.node, ""), "missing (required)");
      return;
    }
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
    Frame& f = frames_.back();
    f.known.push_back(key);
    const YAML::Node n = lookup(f, key);
    if (!n.IsDefined()) {
      if (strict_ && f.present) add(key, where(f.node, ""), "missing (required)");
      return;
    }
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
