// Tables II–IV and Lipschitz bounds from run directories and evaluated episodes.
#include "hyperrl/eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <tuple>

#include "hyperrl/core/error.h"
#include "hyperrl/env/task_spec.h"
#include "hyperrl/eval/protocol.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/nn/analysis.h"

namespace hyperrl::eval {

namespace fs = std::filesystem;

namespace {

// Iterations, time and steps from the last row of progress.csv.
void read_progress(const fs::path& csv, RunFacts* f) {
  f->seconds_per_iteration = std::numeric_limits<double>::quiet_NaN();
  std::ifstream in(csv);
  if (!in) return;
  std::string header, line, last;
  std::getline(in, header);
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  if (last.empty()) return;
  auto split = [](const std::string& s) {
    std::vector<std::string> v;
    std::stringstream ss(s);
    for (std::string x; std::getline(ss, x, ',');) v.push_back(x);
    return v;
  };
  const auto keys = split(header), vals = split(last);
  auto get = [&](const std::string& k) -> double {
    for (std::size_t i = 0; i < keys.size() && i < vals.size(); ++i)
      if (keys[i] == k) return std::strtod(vals[i].c_str(), nullptr);
    return std::numeric_limits<double>::quiet_NaN();
  };
  const double it = get("time/iterations"), t = get("time/time_elapsed"),
               n = get("time/total_timesteps");
  if (std::isfinite(it) && it > 0) {
    f->iterations = static_cast<int64_t>(it);
    if (std::isfinite(t)) f->seconds_per_iteration = t / it;
  }
  if (std::isfinite(n)) f->timesteps = static_cast<int64_t>(n);
}

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}
std::string thousands(int64_t v) {
  std::string s = std::to_string(v), out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (i && (s.size() - i) % 3 == 0) out += ',';
    out += s[i];
  }
  return out;
}

// Per-variant, per-protocol rudder MPE/MaxPE spreads over seeds.
struct RudderCells {
  Spread mpe[2], maxpe[2];  // [static, flutter]
};
std::map<std::string, RudderCells> rudder_cells(const std::vector<RunFacts>& runs,
                                                const std::vector<EpisodeRecord>& records) {
  const auto s = summarise(records);
  std::map<std::string, RudderCells> out;
  for (const auto& r : runs) {
    auto& c = out[r.variant];
    const char* protos[2] = {"static", "flutter"};
    for (int p = 0; p < 2; ++p) {
      auto it = s.find({r.label, protos[p], "rudder"});
      if (it == s.end()) continue;
      c.mpe[p].v.push_back(it->second.mpe_mean);
      c.maxpe[p].v.push_back(it->second.maxpe_mean);
    }
  }
  return out;
}

// Variants in the paper's order, then any others in first-seen order.
std::vector<std::string> variant_order(const std::vector<RunFacts>& runs) {
  std::vector<std::string> seen;
  for (const auto& r : runs)
    if (std::find(seen.begin(), seen.end(), r.variant) == seen.end()) seen.push_back(r.variant);
  sort_paper_order(seen);
  return seen;
}
const RunFacts* first_of(const std::vector<RunFacts>& runs, const std::string& variant) {
  for (const auto& r : runs)
    if (r.variant == variant) return &r;
  return nullptr;
}

void rudder_table(const std::vector<std::string>& variants,
                  const std::map<std::string, RudderCells>& cells, bool with_lipschitz,
                  const std::vector<RunFacts>& runs, std::string* md, std::string* csv) {
  std::ostringstream m, c;
  m << "| policy | static MPE | static MaxPE | flutter MPE | flutter MaxPE |"
    << (with_lipschitz ? " Lipschitz (λ=0) | Lipschitz (worst λ) |" : "") << "\n";
  m << "|---|---:|---:|---:|---:|" << (with_lipschitz ? "---:|---:|" : "") << "\n";
  c << "policy,seeds,static_mpe,static_maxpe,flutter_mpe,flutter_maxpe"
    << (with_lipschitz ? ",lipschitz_nominal,lipschitz_worst" : "") << "\n";
  for (const auto& v : variants) {
    auto it = cells.find(v);
    if (it == cells.end()) continue;
    const RudderCells& x = it->second;
    Spread ln, lw;
    for (const auto& r : runs)
      if (r.variant == v) {
        ln.v.push_back(r.lipschitz_nominal);
        lw.v.push_back(r.lipschitz_worst);
      }
    m << "| " << v << " | " << x.mpe[0].md() << " | " << x.maxpe[0].md() << " | " << x.mpe[1].md()
      << " | " << x.maxpe[1].md() << " |";
    if (with_lipschitz) m << " " << ln.md() << " | " << lw.md() << " |";
    m << "\n";
    c << v << ',' << ln.v.size() << ',' << num(x.mpe[0].mean()) << ',' << num(x.maxpe[0].mean())
      << ',' << num(x.mpe[1].mean()) << ',' << num(x.maxpe[1].mean());
    if (with_lipschitz) c << ',' << num(ln.mean()) << ',' << num(lw.mean());
    c << "\n";
  }
  *md = m.str();
  *csv = c.str();
}

}  // namespace

RunFacts run_facts(const std::string& run_dir) {
  RunFacts f;
  fs::path p(run_dir);
  if (p.filename().empty()) p = p.parent_path();
  f.label = policy_label(run_dir);
  f.variant = variant_of(f.label);
  const std::string weights = nn::find_policy_weights(run_dir);
  nn::LoadedPolicy lp = nn::load_policy(weights);
  const nn::ModelConfig& cfg = lp.config;
  f.architecture = nn::architecture_name(cfg);
  f.kind = cfg.kind;
  f.lora_rank = cfg.kind == "lora" ? cfg.lora_rank : 0;
  f.hyper_critic = cfg.hyper_critic;
  const nn::ParamCount pc = lp.model->parameter_count();
  f.params_real = pc.real;
  f.params_sb3 = pc.sb3_equivalent;
  f.actor_flops = nn::actor_flops(cfg, lp.dims);
  const nn::ActorSnapshot snap = lp.model->actor_snapshot();
  f.lipschitz_nominal =
      nn::lipschitz_bound(snap, std::vector<float>(static_cast<std::size_t>(lp.dims.lam), 0.f))
          .bound;
  // The failure grid of the run's own task spec (its config.yaml; the defaults without one).
  const std::string config = fs::is_directory(p) && fs::is_regular_file(p / "config.yaml")
                                 ? (p / "config.yaml").string()
                                 : "";
  const env::TaskSpec spec = env::flight_task_spec(config);
  const std::vector<std::vector<float>> lams =
      lp.dims.lam == spec.lam_dim()
          ? spec.failure_grid()
          : std::vector<std::vector<float>>{std::vector<float>(lp.dims.lam, 0.f)};
  f.lipschitz_worst = nn::worst_lipschitz_bound(snap, lams).bound.bound;
  if (fs::is_directory(p))
    read_progress(p / "progress.csv", &f);
  else
    f.seconds_per_iteration = std::numeric_limits<double>::quiet_NaN();
  return f;
}

Report make_report(const std::vector<RunFacts>& runs, const std::vector<EpisodeRecord>& records,
                   const BootstrapOptions& bootstrap,
                   const std::vector<EpisodeRecord>& nominal_lambda,
                   const std::vector<EpisodeRecord>& validation) {
  Report rep;
  // The given runs' episodes (an eval directory may hold more). Pooling needs every seed of a
  // variant on the same set: a run listed twice, or seeds with different episode counts, is an
  // error.
  std::set<std::string> labels;
  for (const auto& f : runs) labels.insert(f.label);
  std::vector<EpisodeRecord> mine;
  std::map<std::tuple<std::string, std::string, int64_t>, int> seen;
  std::map<std::pair<std::string, std::string>, int64_t> count;  // (run, protocol) -> episodes
  for (const auto& r : records) {
    if (!labels.count(r.policy)) continue;
    if (seen[{r.policy, r.protocol, r.index}]++)
      throw Error("report: " + r.policy + " " + r.protocol + " episode " + std::to_string(r.index) +
                  " appears twice (the same run in two --eval directories?)");
    ++count[{r.policy, r.protocol}];
    mine.push_back(r);
  }
  for (const auto& [a, na] : count)
    for (const auto& [b, nb] : count)
      if (a.second == b.second && variant_of(a.first) == variant_of(b.first) && na != nb)
        throw Error("report: seeds of '" + variant_of(a.first) + "' were evaluated on different " +
                    a.second + " sets (" + a.first + ": " + std::to_string(na) + " episodes, " +
                    b.first + ": " + std::to_string(nb) +
                    "); evaluate them together with one --episodes/--seed");
  for (const auto& f : runs)
    if (!records.empty() && std::none_of(count.begin(), count.end(),
                                         [&](const auto& c) { return c.first.first == f.label; }))
      rep.warnings.push_back("run '" + f.label + "' has no episodes in the --eval directories");
  const auto pooled = summarise(pool_seeds(mine));
  rep.table1_md = table1_markdown(pooled);
  rep.table1_csv = table1_csv(pooled);
  rep.seeds_md = seed_spread_markdown(mine);
  rep.seeds_csv = seed_spread_csv(mine);
  rep.fig2_csv = deflection_csv(maxpe_by_deflection(pool_seeds(mine)));
  std::map<std::string, double> lipschitz;
  for (const auto& f : runs) lipschitz[f.label] = f.lipschitz_worst;
  std::vector<EpisodeRecord> mine_nominal_lambda;
  for (const auto& r : nominal_lambda)
    if (labels.count(r.policy)) mine_nominal_lambda.push_back(r);
  rep.study = study_tables(mine, lipschitz, bootstrap, mine_nominal_lambda);
  for (const auto& w : rep.study.warnings) rep.warnings.push_back(w);
  if (!validation.empty()) {
    std::vector<EpisodeRecord> mine_validation, selected;
    for (const auto& r : validation)
      if (labels.count(r.policy)) mine_validation.push_back(r);
    rep.selection = select_on_validation(mine, mine_validation, bootstrap);
    std::set<std::string> chosen;
    for (const auto& [v, run] : rep.selection.chosen) chosen.insert(run);
    for (const auto& r : mine)
      if (chosen.count(r.policy)) selected.push_back(r);
    rep.selected = study_tables(selected, lipschitz, bootstrap);
    for (const auto& w : rep.selection.warnings) rep.warnings.push_back(w);
  }
  const auto variants = variant_order(runs);
  const auto cells = rudder_cells(runs, records);

  // Table II: FiLM and LoRA with and without the hyper-conditioned critic.
  std::vector<std::string> t2;
  for (const auto& v : variants) {
    const RunFacts* r = first_of(runs, v);
    if (r && r->kind != "mlp") {
      // a variant enters when its HC / non-HC partner is present too
      const std::string partner = r->hyper_critic ? v.substr(0, v.size() - 3) : v + "_hc";
      if (first_of(runs, partner)) t2.push_back(v);
    }
  }
  rudder_table(t2, cells, false, runs, &rep.table2_md, &rep.table2_csv);

  // Table III: LoRA ranks (no HC), sorted by rank.
  std::vector<std::pair<int, std::string>> ranked;
  for (const auto& v : variants) {
    const RunFacts* r = first_of(runs, v);
    if (r && r->kind == "lora" && !r->hyper_critic) ranked.push_back({r->lora_rank, v});
  }
  std::sort(ranked.begin(), ranked.end());
  std::vector<std::string> t3;
  for (const auto& [rank, v] : ranked) t3.push_back(v);
  rudder_table(t3, cells, true, runs, &rep.table3_md, &rep.table3_csv);

  // Table IV and the Lipschitz table: one row per variant (seeds averaged where they differ).
  std::ostringstream m4, c4, ml, cl;
  m4 << "| policy | parameters (ours) | parameters (SB3-equivalent) | train time / iter (s) | "
        "actor FLOPs |\n"
     << "|---|---:|---:|---:|---:|\n";
  c4 << "policy,params_real,params_sb3,seconds_per_iteration,actor_flops,iterations,timesteps\n";
  ml << "| policy | Lipschitz bound (λ = 0) | Lipschitz bound (worst training λ) "
        "|\n|---|---:|---:|\n";
  cl << "policy,seed_run,lipschitz_nominal,lipschitz_worst\n";
  for (const auto& v : variants) {
    Spread spi, ln, lw;
    const RunFacts* r0 = first_of(runs, v);
    for (const auto& r : runs) {
      if (r.variant != v) continue;
      if (std::isfinite(r.seconds_per_iteration)) spi.v.push_back(r.seconds_per_iteration);
      ln.v.push_back(r.lipschitz_nominal);
      lw.v.push_back(r.lipschitz_worst);
      cl << v << ',' << r.label << ',' << num(r.lipschitz_nominal) << ',' << num(r.lipschitz_worst)
         << "\n";
    }
    m4 << "| " << v << " | " << thousands(r0->params_real) << " | " << thousands(r0->params_sb3)
       << " | " << spi.md(3) << " | " << thousands(r0->actor_flops) << " |\n";
    c4 << v << ',' << r0->params_real << ',' << r0->params_sb3 << ',' << num(spi.mean()) << ','
       << r0->actor_flops << ',' << r0->iterations << ',' << r0->timesteps << "\n";
    ml << "| " << v << " | " << ln.md() << " | " << lw.md() << " |\n";
  }
  rep.table4_md = m4.str();
  rep.table4_csv = c4.str();
  rep.lipschitz_md = ml.str();
  rep.lipschitz_csv = cl.str();
  return rep;
}

}  // namespace hyperrl::eval
