// Names that become data: a run's name and a policy's label are written unquoted into CSV rows
// (episodes.csv, table1.csv, selection.csv) and Markdown tables, so they may not hold a comma, a
// double quote, a '|' or a control character (a newline among them).
#pragma once

#include <string>
#include <string_view>

namespace hyperrl {

/// What is wrong with `name` as a label ("" when nothing): empty, or the first character it may not
/// hold.
inline std::string label_problem(std::string_view name) {
  if (name.empty()) return "is empty";
  for (const char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (c == ',' || c == '"' || c == '|' || u < 0x20 || u == 0x7F)
      return u < 0x20 || u == 0x7F ? "holds a control character (code " + std::to_string(u) + ")"
                                   : std::string("holds '") + c + "'";
  }
  return "";
}

}  // namespace hyperrl
