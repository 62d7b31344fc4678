// The config layer: errors, rules, YAML parsing (yaml-cpp) and --set overrides; the validating
// Reader is reader.cpp, the output writer.cpp.
#include "hyperrl/config/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "document_impl.h"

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

std::string num_str(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

// "must be in (0, 1], got 1.2" or "" when the value passes.
std::string check_number(const Rule& r, double v) {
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

std::string join(const std::vector<std::string>& v, const char* sep) {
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

}  // namespace hyperrl::config
