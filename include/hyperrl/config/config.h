// The config layer: YAML files -> --set overrides -> typed structs with defaults in C++ member
// initialisers. Every struct lists its fields once, in `void visit(config::Visitor&)`; the same
// list reads, validates and writes the config. All problems of a file are reported together, each
// with file, line, dotted key, rule and value. Nothing past this layer touches a YAML node.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hyperrl/core/error.h"

namespace hyperrl::config {

/// One problem found in a config: where it is and what is wrong.
struct Problem {
  std::string file;     // the YAML file (or "<string>")
  std::string where;    // "line 14", or "--set ppo.gamma=1.2"
  std::string path;     // dotted key, e.g. "ppo.gamma"
  std::string message;  // rule and value, e.g. "must be in (0, 1], got 1.2"
};

/// Every problem of one load, reported together. what() is the full printable report:
///   experiments/lora64.yaml: 2 problems
///     ppo.gamma (line 14): must be in (0, 1], got 1.2
///     model.lora_rnk (line 6): unknown key; did you mean 'lora_rank'?
class ConfigError : public Error {
 public:
  explicit ConfigError(std::vector<Problem> problems);
  const std::vector<Problem>& problems() const { return problems_; }

 private:
  std::vector<Problem> problems_;
};

/// A validation rule for one field. Build with the helpers below; an empty Rule accepts any value
/// of the right type.
struct Rule {
  std::optional<double> lo, hi;  // bounds for numbers and for every element of number lists
  bool lo_open = false, hi_open = false;
  std::vector<std::string> one_of;      // allowed strings
  std::optional<std::size_t> size;      // exact list length
  std::optional<std::size_t> max_size;  // longest list
  bool non_empty = false;               // strings and lists
};
Rule range(double lo, double hi);        // [lo, hi]
Rule open_closed(double lo, double hi);  // (lo, hi]
Rule positive();                         // > 0
Rule non_negative();                     // >= 0
Rule at_least(double lo);                // >= lo
Rule one_of(std::vector<std::string> allowed);
Rule list_size(std::size_t n);
Rule non_empty();

/// The visitor a struct's visit() talks to. Implementations read (and validate), or write YAML.
class Visitor {
 public:
  virtual ~Visitor() = default;
  virtual void field(std::string_view key, bool& v, const Rule& rule = {}) = 0;
  virtual void field(std::string_view key, int& v, const Rule& rule = {}) = 0;
  virtual void field(std::string_view key, int64_t& v, const Rule& rule = {}) = 0;
  virtual void field(std::string_view key, double& v, const Rule& rule = {}) = 0;
  virtual void field(std::string_view key, std::string& v, const Rule& rule = {}) = 0;
  virtual void field(std::string_view key, std::vector<double>& v, const Rule& rule = {}) = 0;
  virtual void field(std::string_view key, std::vector<int>& v, const Rule& rule = {}) = 0;
  virtual void field(std::string_view key, std::vector<std::string>& v, const Rule& rule = {}) = 0;

  /// A nested mapping: `s.visit(*this)` runs inside it.
  template <class S>
  void section(std::string_view key, S& s) {
    if (begin_section(key)) {
      s.visit(*this);
      end_section();
    }
  }
  /// A key (field or section) of this section that now lives at the dotted path `to` (from the
  /// document's root, e.g. "env.experimental.envelope"): a reader takes the value found here as the
  /// value of `to`, which must be visited later in the same read (files written before the move
  /// keep loading; both places set is a problem). Writers write `to` only.
  virtual void moved(std::string_view key, std::string_view to) {
    (void)key;
    (void)to;
  }
  /// Adds a problem at the current section (used by cross-field checks in visit()).
  virtual void fail(std::string_view key, const std::string& message) = 0;
  /// True while reading (cross-field checks only make sense then).
  virtual bool reading() const = 0;

 protected:
  virtual bool begin_section(std::string_view key) = 0;
  virtual void end_section() = 0;
};

/// A parsed YAML document plus the --set overrides applied to it.
class Document {
 public:
  /// Parses a file. Throws ConfigError (with the line) on YAML syntax errors or a missing file.
  static Document load_file(const std::string& path);
  /// Parses text; `name` stands in for the file name in messages.
  static Document parse(const std::string& text, const std::string& name = "<string>");
  /// Applies "a.b.c=value" (value parsed as YAML scalar/flow). Throws ConfigError on bad syntax.
  void set(const std::string& assignment);
  /// The file name used in messages.
  const std::string& file() const;
  /// A string field at the top level, or "" if absent (e.g. to find an experiment's aircraft file).
  std::string top_level_string(const std::string& key) const;
  /// The keys of the top-level mapping, in file order (none for an empty document).
  std::vector<std::string> top_level_keys() const;

  Document(Document&&) noexcept;
  Document& operator=(Document&&) noexcept;
  ~Document();

 private:
  friend class Reader;
  struct Impl;
  explicit Document(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Reads a Document into a struct through its visit(). Missing keys keep their C++ defaults unless
/// `strict`, in which case every field must be present (used for aircraft files).
void read(const Document& doc, const std::string& root_key, bool strict,
          const std::function<void(Visitor&)>& visit);

/// Serialises a struct through its visit() as YAML text.
std::string write(const std::function<void(Visitor&)>& visit);

/// Loads `T` from a document; throws ConfigError listing every problem.
template <class T>
T load(const Document& doc, bool strict = false) {
  T t;
  read(doc, "", strict, [&](Visitor& v) { t.visit(v); });
  return t;
}

/// Loads `T` from a file with optional --set overrides.
template <class T>
T load_file(const std::string& path, const std::vector<std::string>& overrides = {},
            bool strict = false) {
  Document doc = Document::load_file(path);
  for (const auto& o : overrides) doc.set(o);
  return load<T>(doc, strict);
}

/// The first line at which two of write()'s texts differ: its dotted key and the two values
/// ("(absent)" past a text's end, "(a section)" for a section); an empty key when they are equal.
struct Difference {
  std::string key, a, b;
};
Difference first_difference(const std::string& a, const std::string& b);

/// The resolved config as YAML.
template <class T>
std::string to_yaml(const T& t) {
  T copy = t;
  return write([&](Visitor& v) { copy.visit(v); });
}

/// Closest candidate by edit distance, or "" when none is close enough to suggest.
std::string did_you_mean(const std::string& key, const std::vector<std::string>& candidates);

}  // namespace hyperrl::config
