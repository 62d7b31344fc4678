// `hyperrl report RUN... --eval DIR --out DIR`: Table I over seeds, the seed spread, Tables II–IV
// and Lipschitz bounds, and the study's statistics: Table I with bootstrap intervals, paired
// differences and a verdict per claim of the paper (Markdown + CSV; docs/statistics.md).
#include "hyperrl/eval/report.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "commands.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"

namespace hyperrl::cli {
namespace {

/// (protocol, seed) of every set an eval directory flew, from the sets.csv `hyperrl eval` writes.
std::set<std::pair<std::string, std::string>> sets_of(const std::string& dir) {
  const std::filesystem::path csv = std::filesystem::path(dir) / "sets.csv";
  std::ifstream in(csv);
  if (!in)
    throw Error("report: cannot read '" + csv.string() +
                "': without it the validation set cannot be told from the reported sets "
                "(evaluate again with this version of `hyperrl eval`)");
  std::set<std::pair<std::string, std::string>> out;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    const auto a = line.find(','), b = line.find(',', a == std::string::npos ? a : a + 1);
    if (a == std::string::npos || b == std::string::npos)
      throw Error("report: '" + csv.string() + "': malformed line '" + line + "'");
    out.insert({line.substr(0, a), line.substr(a + 1, b - a - 1)});
  }
  return out;
}

/// Throws unless every validation set is another set than every reported one.
void check_disjoint(const std::vector<std::string>& validation,
                    const std::vector<std::string>& reported) {
  std::vector<std::set<std::pair<std::string, std::string>>> rep;
  for (const auto& r : reported) rep.push_back(sets_of(r));
  for (const auto& v : validation)
    for (std::size_t i = 0; i < reported.size(); ++i)
      for (const auto& s : sets_of(v))
        if (rep[i].count(s))
          throw Error("report: --validation '" + v + "' flew the reported " + s.first +
                      " set of '" + reported[i] + "' (seed " + s.second +
                      "); evaluate the validation with another `hyperrl eval --seed`");
}

}  // namespace

void add_report_command(CLI::App& app) {
  struct Opts {
    std::vector<std::string> runs;
    std::vector<std::string> evals;
    std::vector<std::string> evals_nominal_lambda;
    std::vector<std::string> validation;
    std::string out = "report";
    eval::BootstrapOptions bootstrap;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand(
      "report", "Table I over seeds, Tables II–IV and Lipschitz bounds from runs and eval outputs");
  sub->add_option("runs", o->runs, "run directories (or weights files)")->required();
  sub->add_option("--eval", o->evals, "directories written by `hyperrl eval` (their episodes.csv)");
  sub->add_option("--eval-nominal-lambda", o->evals_nominal_lambda,
                  "directories written by `hyperrl eval --lambda nominal` (conditioning.md)");
  sub->add_option("--validation", o->validation,
                  "directories written by `hyperrl eval --seed S` on another set: select each "
                  "variant's best run there, as the paper does (selection.md, selected_claims.md)");
  sub->add_option("--out", o->out, "output directory")->capture_default_str();
  sub->add_option("--resamples", o->bootstrap.resamples,
                  "bootstrap resamples per interval (seeds and episodes, docs/statistics.md)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  sub->add_option("--level", o->bootstrap.level, "confidence level of the intervals")
      ->capture_default_str()
      ->check(CLI::Range(0.5, 0.999));
  on_run(sub, [o] {
    namespace fs = std::filesystem;
    std::vector<eval::RunFacts> runs;
    for (const auto& r : o->runs) runs.push_back(eval::run_facts(r));
    const auto read = [](const std::vector<std::string>& dirs) {
      std::vector<eval::EpisodeRecord> records;
      for (const auto& e : dirs) {
        const fs::path csv = fs::path(e) / "episodes.csv";
        std::ifstream in(csv);
        if (!in)
          throw Error("report: cannot read '" + csv.string() + "' (run `hyperrl eval` first)");
        std::stringstream ss;
        ss << in.rdbuf();
        auto recs = eval::parse_episodes_csv(ss.str(), csv.string());
        records.insert(records.end(), recs.begin(), recs.end());
      }
      return records;
    };
    const std::vector<eval::EpisodeRecord> records = read(o->evals);
    if (!o->validation.empty()) check_disjoint(o->validation, o->evals);
    const eval::Report rep = eval::make_report(runs, records, o->bootstrap,
                                               read(o->evals_nominal_lambda), read(o->validation));
    for (const auto& w : rep.warnings) std::cerr << "report: warning: " << w << "\n";
    // one set, as eval's: staged beside --out, swapped in whole, one report per folder at a time
    OutputSet set(o->out, "report");
    const fs::path& out = set.staging();
    const std::pair<const char*, const std::string*> files[] = {
        {"table1.md", &rep.table1_md},
        {"table1.csv", &rep.table1_csv},
        {"seeds.md", &rep.seeds_md},
        {"seeds.csv", &rep.seeds_csv},
        {"maxpe_by_deflection.csv", &rep.fig2_csv},
        {"table2.md", &rep.table2_md},
        {"table2.csv", &rep.table2_csv},
        {"table3.md", &rep.table3_md},
        {"table3.csv", &rep.table3_csv},
        {"table4.md", &rep.table4_md},
        {"table4.csv", &rep.table4_csv},
        {"lipschitz.md", &rep.lipschitz_md},
        {"lipschitz.csv", &rep.lipschitz_csv},
        {"intervals.md", &rep.study.intervals_md},
        {"intervals.csv", &rep.study.intervals_csv},
        {"paired.md", &rep.study.paired_md},
        {"paired.csv", &rep.study.paired_csv},
        {"failure_vs_nominal.md", &rep.study.failure_md},
        {"failure_vs_nominal.csv", &rep.study.failure_csv},
        {"claims.md", &rep.study.claims_md},
        {"claims.csv", &rep.study.claims_csv},
        {"conditioning.md", &rep.study.conditioning_md},
        {"conditioning.csv", &rep.study.conditioning_csv}};
    for (const auto& [name, text] : files) write_file_atomic((out / name).string(), *text);
    const std::pair<const char*, const std::string*> selection_files[] = {
        {"selection.md", &rep.selection.md},
        {"selection.csv", &rep.selection.csv},
        {"selected_claims.md", &rep.selected.claims_md},
        {"selected_claims.csv", &rep.selected.claims_csv}};
    if (!o->validation.empty())
      for (const auto& [name, text] : selection_files)
        write_file_atomic((out / name).string(), *text);
    set.commit();
    if (!records.empty())
      std::cout << "## Table I over seeds (mean; WC the worst of all seeds)\n\n"
                << rep.table1_md << "\n## Seed spread (all actuators)\n\n"
                << rep.seeds_md << "\n";
    std::cout << "## Table II: HC vs non-HC (rudder)\n\n"
              << rep.table2_md << "\n## Table III: LoRA rank (rudder)\n\n"
              << rep.table3_md << "\n## Table IV: complexity\n\n"
              << rep.table4_md << "\n## Lipschitz bounds\n\n"
              << rep.lipschitz_md;
    if (!records.empty())
      std::cout << "\n## The paper's claims (" << static_cast<int>(o->bootstrap.level * 100 + 0.5)
                << " % bootstrap intervals over seeds and episodes; intervals.md, paired.md)\n\n"
                << rep.study.claims_md;
    if (!o->validation.empty())
      std::cout << "\n## The paper's selection: each variant's best run on the validation set "
                   "(selection.md)\n\n"
                << rep.selection.md
                << "\n## The claims on the selected runs alone (intervals over episodes only: "
                   "they ignore the seed variance that claims.md includes)\n\n"
                << rep.selected.claims_md;
    return 0;
  });
}

}  // namespace hyperrl::cli
