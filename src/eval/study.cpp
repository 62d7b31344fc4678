// The study's statistics: Table I with intervals, paired differences, claim verdicts.
#include "hyperrl/eval/study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "hyperrl/core/error.h"

namespace hyperrl::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Rec = const EpisodeRecord*;
using Episodes = std::map<int64_t, Rec>;  // episode index -> record

struct Index {
  std::vector<std::string> variants;                     // paper order
  std::map<std::string, std::vector<std::string>> runs;  // variant -> its run labels, sorted
  std::map<std::string, std::map<std::string, Episodes>> by_run;  // run -> protocol -> episodes
};

Index index_records(const std::vector<EpisodeRecord>& records) {
  Index ix;
  for (const auto& r : records) {
    ix.by_run[r.policy][r.protocol][r.index] = &r;
    auto& runs = ix.runs[variant_of(r.policy)];
    if (std::find(runs.begin(), runs.end(), r.policy) == runs.end()) runs.push_back(r.policy);
  }
  for (auto& [v, runs] : ix.runs) {
    std::sort(runs.begin(), runs.end());
    ix.variants.push_back(v);
  }
  sort_paper_order(ix.variants);
  return ix;
}

enum class Field { mpe, maxpe };
double value_of(const EpisodeRecord& r, Field f) { return f == Field::mpe ? r.mpe : r.maxpe; }

const Episodes* episodes_in(const Index& ix, const std::string& run, const std::string& protocol) {
  auto r = ix.by_run.find(run);
  if (r == ix.by_run.end()) return nullptr;
  auto p = r->second.find(protocol);
  return p == r->second.end() ? nullptr : &p->second;
}

/// Episodes of `protocol` flown by the variant's first run with this actuator ("all": any) and
/// λ̄ (NaN: any).
std::vector<int64_t> select(const Index& ix, const std::string& variant,
                            const std::string& protocol, const std::string& actuator, double lam) {
  std::vector<int64_t> out;
  const Episodes* e = episodes_in(ix, ix.runs.at(variant).front(), protocol);
  if (!e) return out;
  for (const auto& [k, r] : *e)
    if ((actuator == "all" || r->actuator == actuator) && (std::isnan(lam) || r->lam_bar == lam))
      out.push_back(k);
  return out;
}

/// The variant's runs × the given episodes. Every run must have flown every episode, with the
/// failure the reference records give it (when `reference` is set); otherwise an empty grid and
/// the reason in *why.
Grid grid(const Index& ix, const std::string& variant, const std::string& protocol,
          const std::vector<int64_t>& eps, Field f, const Episodes* reference, std::string* why) {
  const auto& runs = ix.runs.at(variant);
  Grid g{runs.size(), eps.size(), {}};
  g.v.reserve(runs.size() * eps.size());
  for (const auto& run : runs) {
    const Episodes* e = episodes_in(ix, run, protocol);
    for (int64_t k : eps) {
      auto it = e ? e->find(k) : Episodes::const_iterator{};
      if (!e || it == e->end()) {
        *why = run + " has no " + protocol + " episode " + std::to_string(k);
        return {};
      }
      if (reference) {
        const Rec want = reference->at(k);
        if (it->second->actuator != want->actuator || it->second->lam_bar != want->lam_bar) {
          *why = run + " flew " + protocol + " episode " + std::to_string(k) +
                 " with another failure (a different episode set?)";
          return {};
        }
      }
      g.v.push_back(value_of(*it->second, f));
    }
  }
  return g;
}

std::string num(double v) {
  if (!std::isfinite(v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
std::string fmt(double v, int prec = 2) {
  if (!std::isfinite(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}
std::string csv3(const Estimate& e) { return num(e.value) + ',' + num(e.lo) + ',' + num(e.hi); }

/// Actuator groups of a protocol, in the paper's order, then "all" (failure protocols).
std::vector<std::string> actuator_groups(const Index& ix, const std::string& protocol) {
  static const char* kOrder[] = {"right_aileron", "left_aileron", "rudder", "none"};
  std::vector<std::string> seen;
  for (const auto& [run, protos] : ix.by_run) {
    auto p = protos.find(protocol);
    if (p == protos.end()) continue;
    for (const auto& [k, r] : p->second)
      if (std::find(seen.begin(), seen.end(), r->actuator) == seen.end())
        seen.push_back(r->actuator);
  }
  std::vector<std::string> out;
  for (const char* a : kOrder)
    if (std::find(seen.begin(), seen.end(), a) != seen.end()) out.push_back(a);
  for (const auto& a : seen)
    if (std::find(out.begin(), out.end(), a) == out.end()) out.push_back(a);
  if (protocol != "nominal" && out.size() > 1) out.push_back("all");
  return out;
}

/// One cell of a variant's table: a protocol, an actuator group, its episodes and the records of
/// the variant's first run that fix each episode's failure.
struct Cell {
  std::string protocol, actuator;
  std::vector<int64_t> episodes;
  const Episodes* reference;
};

/// Calls f(cell) for every cell of the variant (protocol × actuator group) that holds episodes.
template <class F>
void for_each_cell(const Index& ix, const std::string& v, std::initializer_list<const char*> protos,
                   F&& f) {
  for (const char* p : protos)
    for (const auto& a : actuator_groups(ix, p)) {
      Cell c{p, a, select(ix, v, p, a, kNaN), episodes_in(ix, ix.runs.at(v).front(), p)};
      if (!c.episodes.empty()) f(c);
    }
}

const std::vector<Statistic> kMaxpeStats{
    {StatKind::mean}, {StatKind::quantile, 0.99}, {StatKind::sd}};

struct Claim {
  std::string id, text, a, b, protocol, actuator;
  int sign;        // the paper's direction of a − b
  bool lipschitz;  // on the worst-λ Lipschitz bound instead of the mean MaxPE
};

std::vector<Claim> paper_claims(const Index& ix) {
  std::vector<Claim> c;
  for (const auto& v : ix.variants)
    if (v != "mlp")
      for (const char* act : {"rudder", "all"})
        c.push_back({"1", std::string("hypernetworks beat the MLP under flutter (") + act + ")", v,
                     "mlp", "flutter", act, -1, false});
  for (const char* p : {"flutter", "static"}) {
    c.push_back({"2", "FiLM gains from the hyper-conditioned critic", "film_hc", "film", p,
                 "rudder", -1, false});
    c.push_back({"2", "LoRA loses from the hyper-conditioned critic", "lora16_hc", "lora16", p,
                 "rudder", +1, false});
  }
  c.push_back({"3", "the error under rudder flutter falls with the LoRA rank", "lora64", "lora8",
               "flutter", "rudder", -1, false});
  c.push_back(
      {"4", "the Lipschitz bound falls with the LoRA rank", "lora64", "lora8", "", "", -1, true});
  return c;
}

}  // namespace

StudyTables study_tables(const std::vector<EpisodeRecord>& records,
                         const std::map<std::string, double>& lipschitz_worst,
                         const BootstrapOptions& o,
                         const std::vector<EpisodeRecord>& nominal_lambda) {
  StudyTables t;
  const Index ix = index_records(records);
  const int pct = static_cast<int>(std::lround(o.level * 100));

  // --- Table I with intervals ---
  std::ostringstream im, ic;
  im << "| policy | protocol | actuator | seeds × episodes | mean MPE | mean MaxPE | Q99 MaxPE | "
        "SD MaxPE | WC |\n|---|---|---|---|---:|---:|---:|---:|---:|\n";
  ic << "policy,protocol,actuator,seeds,episodes,mpe_mean,mpe_lo,mpe_hi,maxpe_mean,maxpe_lo,"
        "maxpe_hi,maxpe_q99,maxpe_q99_lo,maxpe_q99_hi,maxpe_sd,maxpe_sd_lo,maxpe_sd_hi,"
        "maxpe_worst\n";
  for (const auto& v : ix.variants)
    for_each_cell(ix, v, {"static", "flutter", "nominal"}, [&](const Cell& c) {
      const auto& [p, a, eps, ref] = c;
      std::string why;
      const Grid gm = grid(ix, v, p, eps, Field::mpe, ref, &why);
      const Grid gx = grid(ix, v, p, eps, Field::maxpe, ref, &why);
      if (gx.empty()) {
        t.warnings.push_back("intervals: " + v + " " + p + " " + a + " left out: " + why);
        return;
      }
      const Estimate mpe = bootstrap(gm, Statistic{}, o);
      const auto x = bootstrap(gx, kMaxpeStats, o);
      const double worst = *std::max_element(gx.v.begin(), gx.v.end());
      im << "| " << v << " | " << p << " | " << a << " | " << gx.seeds << " × " << gx.episodes
         << " | " << format_estimate(mpe) << " | " << format_estimate(x[0]) << " | "
         << format_estimate(x[1]) << " | " << format_estimate(x[2]) << " | " << fmt(worst)
         << " |\n";
      ic << v << ',' << p << ',' << a << ',' << gx.seeds << ',' << gx.episodes << ',' << csv3(mpe)
         << ',' << csv3(x[0]) << ',' << csv3(x[1]) << ',' << csv3(x[2]) << ',' << num(worst)
         << "\n";
    });
  t.intervals_md = im.str();
  t.intervals_csv = ic.str();

  // --- variant − MLP, same episodes ---
  std::ostringstream pm, pc;
  pm << "| policy − mlp | protocol | actuator | Δ mean MPE | Δ mean MaxPE | Δ Q99 MaxPE |\n"
        "|---|---|---|---:|---:|---:|\n";
  pc << "policy,baseline,protocol,actuator,seeds,baseline_seeds,episodes,d_mpe,d_mpe_lo,d_mpe_hi,"
        "d_maxpe,d_maxpe_lo,d_maxpe_hi,d_maxpe_q99,d_maxpe_q99_lo,d_maxpe_q99_hi\n";
  if (ix.runs.count("mlp"))
    for (const auto& v : ix.variants) {
      if (v == "mlp") continue;
      for_each_cell(ix, v, {"static", "flutter", "nominal"}, [&](const Cell& c) {
        const auto& [p, a, eps, ref] = c;
        std::string why;
        const Grid am = grid(ix, v, p, eps, Field::mpe, ref, &why);
        const Grid ax = grid(ix, v, p, eps, Field::maxpe, ref, &why);
        const Grid bm = grid(ix, "mlp", p, eps, Field::mpe, ref, &why);
        const Grid bx = grid(ix, "mlp", p, eps, Field::maxpe, ref, &why);
        if (ax.empty() || bx.empty()) {
          t.warnings.push_back("paired: " + v + " − mlp " + p + " " + a + " left out: " + why);
          return;
        }
        const Estimate dm = bootstrap_difference(am, bm, Statistic{}, false, o);
        const auto dx = bootstrap_difference(
            ax, bx, std::vector<Statistic>{kMaxpeStats[0], kMaxpeStats[1]}, false, o);
        pm << "| " << v << " | " << p << " | " << a << " | " << format_estimate(dm) << " | "
           << format_estimate(dx[0]) << " | " << format_estimate(dx[1]) << " |\n";
        pc << v << ",mlp," << p << ',' << a << ',' << ax.seeds << ',' << bx.seeds << ','
           << ax.episodes << ',' << csv3(dm) << ',' << csv3(dx[0]) << ',' << csv3(dx[1]) << "\n";
      });
    }
  t.paired_md = pm.str();
  t.paired_csv = pc.str();

  // --- failure − nominal, same runs and episode index, per actuator and λ̄ ---
  std::ostringstream fm, fc;
  fm << "| policy | protocol | actuator | λ̄ | seeds × episodes | Δ mean MaxPE (failure − nominal) "
        "|\n|---|---|---|---:|---|---:|\n";
  fc << "policy,protocol,actuator,lam_bar,seeds,episodes,d_maxpe,d_maxpe_lo,d_maxpe_hi\n";
  for (const auto& v : ix.variants)
    for (const char* p : {"static", "flutter"})
      for (const auto& a : actuator_groups(ix, p)) {
        if (a == "all") continue;
        std::vector<double> lams;
        const Episodes* ref = episodes_in(ix, ix.runs.at(v).front(), p);
        if (!ref) continue;
        for (const auto& [k, r] : *ref)
          if (r->actuator == a && std::find(lams.begin(), lams.end(), r->lam_bar) == lams.end())
            lams.push_back(r->lam_bar);
        std::sort(lams.begin(), lams.end());
        for (double lam : lams) {
          const auto eps = select(ix, v, p, a, lam);
          std::string why;
          const Grid gf = grid(ix, v, p, eps, Field::maxpe, ref, &why);
          const Grid gn = grid(ix, v, "nominal", eps, Field::maxpe, nullptr, &why);
          if (gf.empty() || gn.empty()) {
            if (episodes_in(ix, ix.runs.at(v).front(), "nominal"))
              t.warnings.push_back("failure − nominal: " + v + " " + p + " " + a +
                                   " left out: " + why);
            break;
          }
          const Estimate d = bootstrap_difference(gf, gn, Statistic{}, true, o);
          fm << "| " << v << " | " << p << " | " << a << " | " << fmt(lam, 3) << " | " << gf.seeds
             << " × " << gf.episodes << " | " << format_estimate(d) << " |\n";
          fc << v << ',' << p << ',' << a << ',' << num(lam) << ',' << gf.seeds << ','
             << gf.episodes << ',' << csv3(d) << "\n";
        }
      }
  t.failure_md = fm.str();
  t.failure_csv = fc.str();

  // --- does conditioning matter: λ replaced by the nominal vector, same runs and episodes ---
  if (!nominal_lambda.empty()) {
    const Index nx = index_records(nominal_lambda);
    std::ostringstream km, kc;
    km << "| policy | protocol | actuator | seeds × episodes | mean MaxPE, true λ | mean MaxPE, "
          "λ = 0 | Δ (λ = 0 − true λ) |\n|---|---|---|---|---:|---:|---:|\n";
    kc << "policy,protocol,actuator,seeds,episodes,maxpe_true,maxpe_nominal_lambda,d_maxpe,"
          "d_maxpe_lo,d_maxpe_hi\n";
    for (const auto& v : ix.variants) {
      if (!nx.runs.count(v)) continue;
      if (nx.runs.at(v) != ix.runs.at(v)) {
        t.warnings.push_back("conditioning: " + v +
                             " has other runs in the --lambda nominal evaluation; left out");
        continue;
      }
      for_each_cell(ix, v, {"static", "flutter"}, [&](const Cell& c) {
        const auto& [p, a, eps, ref] = c;
        std::string why;
        const Grid g1 = grid(ix, v, p, eps, Field::maxpe, ref, &why);
        const Grid g0 = grid(nx, v, p, eps, Field::maxpe, ref, &why);
        if (g1.empty() || g0.empty()) {
          t.warnings.push_back("conditioning: " + v + " " + p + " " + a + " left out: " + why);
          return;
        }
        const Estimate d = bootstrap_difference(g0, g1, Statistic{}, true, o);
        std::vector<double> c1 = g1.v, c0 = g0.v;
        const double m1 = Statistic{}(c1), m0 = Statistic{}(c0);
        km << "| " << v << " | " << p << " | " << a << " | " << g1.seeds << " × " << g1.episodes
           << " | " << fmt(m1) << " | " << fmt(m0) << " | " << format_estimate(d) << " |\n";
        kc << v << ',' << p << ',' << a << ',' << g1.seeds << ',' << g1.episodes << ',' << num(m1)
           << ',' << num(m0) << ',' << csv3(d) << "\n";
      });
    }
    t.conditioning_md = km.str();
    t.conditioning_csv = kc.str();
  }

  // --- the paper's claims ---
  std::ostringstream cm, cc;
  cm << "| claim | the paper says | difference | on | estimate [" << pct
     << " % interval] | verdict | seeds per variant to separate |\n"
        "|---|---|---|---|---:|---|---:|\n";
  cc << "claim,text,a,b,protocol,actuator,statistic,predicted_sign,d,lo,hi,verdict,seeds_a,"
        "seeds_b,seeds_to_separate\n";
  BootstrapOptions ep_only = o;
  ep_only.resample_seeds = false;
  for (const Claim& c : paper_claims(ix)) {
    if (!ix.runs.count(c.a) || !ix.runs.count(c.b)) continue;
    Grid ga, gb;
    std::string on, stat, why;
    if (c.lipschitz) {
      auto lip = [&](const std::string& v) {
        Grid g{0, 1, {}};
        for (const auto& run : ix.runs.at(v)) {
          auto it = lipschitz_worst.find(run);
          if (it == lipschitz_worst.end()) return Grid{};
          g.v.push_back(it->second);
          ++g.seeds;
        }
        return g;
      };
      ga = lip(c.a);
      gb = lip(c.b);
      on = "worst-λ Lipschitz bound";
      stat = "lipschitz_worst";
      why = "a run without a Lipschitz bound";
    } else {
      const auto eps = select(ix, c.a, c.protocol, c.actuator, kNaN);
      if (eps.empty()) continue;  // the protocol was not evaluated
      const Episodes* ref = episodes_in(ix, ix.runs.at(c.a).front(), c.protocol);
      ga = grid(ix, c.a, c.protocol, eps, Field::maxpe, ref, &why);
      gb = grid(ix, c.b, c.protocol, eps, Field::maxpe, ref, &why);
      on = c.protocol + " " + c.actuator + " mean MaxPE";
      stat = "maxpe_mean";
    }
    if (ga.empty() || gb.empty()) {
      t.warnings.push_back("claim " + c.id + " (" + c.a + " − " + c.b + ") left out: " + why);
      continue;
    }
    const Estimate d = bootstrap_difference(ga, gb, Statistic{}, false, o);
    const Estimate de = bootstrap_difference(ga, gb, Statistic{}, false, ep_only);
    const Verdict ver = verdict(d, c.sign);
    const std::int64_t need =
        ver == Verdict::not_separable ? seeds_to_separate(d, de, std::max(ga.seeds, gb.seeds)) : 0;
    const bool one_seed = std::max(ga.seeds, gb.seeds) < 2 && !c.lipschitz;
    const std::string need_s = ver != Verdict::not_separable ? "–"
                               : one_seed ? "– (one seed: no seed variance to scale)"
                               : need < 0 ? "not by seeds"
                                          : std::to_string(need);
    cm << "| " << c.id << " | " << c.text << " | " << c.a << " − " << c.b << " ("
       << (c.sign < 0 ? "< 0" : "> 0") << ") | " << on << " | " << format_estimate(d) << " | "
       << verdict_name(ver) << " | " << need_s << " |\n";
    cc << c.id << ",\"" << c.text << "\"," << c.a << ',' << c.b << ',' << c.protocol << ','
       << c.actuator << ',' << stat << ',' << c.sign << ',' << csv3(d) << ',' << verdict_name(ver)
       << ',' << ga.seeds << ',' << gb.seeds << ',' << need << "\n";
  }
  cm << "| 5 | computational costs | – | Table IV | counted, not sampled | see table4.md | – |\n";
  t.claims_md = cm.str();
  t.claims_csv = cc.str();
  return t;
}

Selection select_on_validation(const std::vector<EpisodeRecord>& reported,
                               const std::vector<EpisodeRecord>& validation,
                               const BootstrapOptions& o) {
  Selection sel;
  const Index ix = index_records(reported);
  struct Score {
    double sum = 0.0;
    std::int64_t n = 0;
    double mean() const { return sum / static_cast<double>(n); }
  };
  std::map<std::string, Score> score;  // run -> validation MaxPE
  for (const auto& r : validation) {
    score[r.policy].sum += r.maxpe;
    ++score[r.policy].n;
  }
  std::ostringstream m, c;
  m << "| policy | selected run (validation mean MaxPE; all runs) | protocol | actuator | episodes "
       "| selected: mean MPE | all runs: mean MPE | selected: mean MaxPE | all runs: mean MaxPE | "
       "selection gain in mean MaxPE (all − selected) |\n"
       "|---|---|---|---|---:|---:|---:|---:|---:|---:|\n";
  c << "policy,selected,validation_maxpe,validation_maxpe_min,validation_maxpe_max,validation_"
       "episodes,runs,protocol,actuator,episodes,sel_mpe,sel_mpe_lo,sel_mpe_hi,all_mpe,all_mpe_lo,"
       "all_mpe_hi,sel_maxpe,sel_maxpe_lo,sel_maxpe_hi,all_maxpe,all_maxpe_lo,all_maxpe_hi,gain,"
       "gain_lo,gain_hi\n";
  for (const auto& v : ix.variants) {
    const auto& runs = ix.runs.at(v);
    std::string best;
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    for (const auto& run : runs) {
      auto it = score.find(run);
      if (it == score.end())
        throw Error("report: run '" + run + "' has no episodes in the --validation directories");
      if (it->second.n != score.at(runs.front()).n)
        throw Error("report: the runs of '" + v + "' flew different validation sets (" +
                    runs.front() + ": " + std::to_string(score.at(runs.front()).n) + " episodes, " +
                    run + ": " + std::to_string(it->second.n) + ")");
      const double x = it->second.mean();
      if (x < lo) best = run;
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    sel.chosen[v] = best;
    // the selected run as a one-run "variant" of its own
    Index one;
    one.variants = {v};
    one.runs[v] = {best};
    one.by_run[best] = ix.by_run.at(best);
    const std::int64_t nval = score.at(best).n;
    for_each_cell(ix, v, {"static", "flutter", "nominal"}, [&](const Cell& cell) {
      const auto& [p, a, eps, ref] = cell;
      if (!(a == "all" || a == "rudder" || p == "nominal")) return;
      std::string why;
      const Grid am = grid(ix, v, p, eps, Field::mpe, ref, &why);
      const Grid ax = grid(ix, v, p, eps, Field::maxpe, ref, &why);
      const Grid sm = grid(one, v, p, eps, Field::mpe, ref, &why);
      const Grid sx = grid(one, v, p, eps, Field::maxpe, ref, &why);
      if (ax.empty() || sx.empty()) {
        sel.warnings.push_back("selection: " + v + " " + p + " " + a + " left out: " + why);
        return;
      }
      const Estimate e_am = bootstrap(am, Statistic{}, o), e_ax = bootstrap(ax, Statistic{}, o);
      const Estimate e_sm = bootstrap(sm, Statistic{}, o), e_sx = bootstrap(sx, Statistic{}, o);
      // all − selected over the same episodes; the selected run is one of all runs, not
      // independent of them, so the interval resamples episodes jointly and seeds of `all`
      const Estimate gain = bootstrap_difference(ax, sx, Statistic{}, false, o);
      m << "| " << v << " | " << best << " (" << fmt(score.at(best).mean()) << "; " << fmt(lo)
        << "–" << fmt(hi) << ", " << runs.size() << " runs × " << nval << ") | " << p << " | " << a
        << " | " << eps.size() << " | " << format_estimate(e_sm) << " | " << format_estimate(e_am)
        << " | " << format_estimate(e_sx) << " | " << format_estimate(e_ax) << " | "
        << format_estimate(gain) << " |\n";
      c << v << ',' << best << ',' << num(score.at(best).mean()) << ',' << num(lo) << ',' << num(hi)
        << ',' << nval << ',' << runs.size() << ',' << p << ',' << a << ',' << eps.size() << ','
        << csv3(e_sm) << ',' << csv3(e_am) << ',' << csv3(e_sx) << ',' << csv3(e_ax) << ','
        << csv3(gain) << "\n";
    });
  }
  sel.md = m.str();
  sel.csv = c.str();
  return sel;
}

}  // namespace hyperrl::eval
