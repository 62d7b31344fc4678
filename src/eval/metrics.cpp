// Aggregation of evaluated episodes into the paper's Table I and Fig. 2 data.
#include "hyperrl/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <regex>
#include <set>
#include <sstream>

#include "hyperrl/core/error.h"

namespace hyperrl::eval {

EpisodeRecord record_of(const env::EpisodeInfo& info, const std::string& policy,
                        const std::string& protocol) {
  EpisodeRecord r;
  static_cast<env::EpisodeInfo&>(r) = info;
  r.policy = policy;
  r.protocol = protocol;
  return r;
}

std::map<SummaryKey, Summary> summarise(const std::vector<EpisodeRecord>& records) {
  std::map<SummaryKey, std::vector<const EpisodeRecord*>> groups;
  for (const auto& r : records) groups[{r.policy, r.protocol, r.actuator}].push_back(&r);
  std::map<SummaryKey, Summary> out;
  for (const auto& [key, rs] : groups) {
    Summary s;
    s.episodes = static_cast<int64_t>(rs.size());
    // Means over the episodes with a path error (a divergence without a finite step has none:
    // it is counted in `divergences`, never scored 0).
    double sum_mpe = 0, sum_max = 0;
    int64_t scored = 0;
    for (const auto* r : rs) {
      if (std::isfinite(r->maxpe)) {
        sum_mpe += r->mpe;
        sum_max += r->maxpe;
        s.maxpe_worst = std::max(s.maxpe_worst, r->maxpe);
        ++scored;
      }
      s.divergences += r->diverged() ? 1 : 0;
      s.departures += r->departed ? 1 : 0;
      s.ground += r->ground() ? 1 : 0;
    }
    const double n = static_cast<double>(scored);
    s.mpe_mean = scored > 0 ? sum_mpe / n : NAN;
    s.maxpe_mean = scored > 0 ? sum_max / n : NAN;
    double ss = 0;
    for (const auto* r : rs)
      if (std::isfinite(r->maxpe)) ss += (r->maxpe - s.maxpe_mean) * (r->maxpe - s.maxpe_mean);
    s.maxpe_sd = scored > 1 ? std::sqrt(ss / (n - 1.0)) : 0.0;
    const auto mean_of = [&](double EpisodeRecord::*f) {
      double t = 0;
      int64_t k = 0;
      for (const auto* r : rs)
        if (std::isfinite(r->*f)) t += r->*f, ++k;
      return k > 0 ? t / static_cast<double>(k) : NAN;
    };
    double EpisodeRecord::*rate[3] = {&EpisodeRecord::rate_rms_e, &EpisodeRecord::rate_rms_a,
                                      &EpisodeRecord::rate_rms_r};
    double EpisodeRecord::*hf[3] = {&EpisodeRecord::hf_share_e, &EpisodeRecord::hf_share_a,
                                    &EpisodeRecord::hf_share_r};
    for (int j = 0; j < 3; ++j) s.rate_rms[j] = mean_of(rate[j]), s.hf_share[j] = mean_of(hf[j]);
    out[key] = s;
  }
  return out;
}

std::vector<DeflectionPoint> maxpe_by_deflection(const std::vector<EpisodeRecord>& records) {
  std::map<std::tuple<std::string, std::string, std::string, double>, std::pair<int64_t, double>>
      acc;
  for (const auto& r : records) {
    auto& a = acc[{r.policy, r.protocol, r.actuator, r.lam_bar}];
    a.first += 1;
    a.second += r.maxpe;
  }
  std::vector<DeflectionPoint> out;
  for (const auto& [k, a] : acc)
    out.push_back({std::get<0>(k), std::get<1>(k), std::get<2>(k), std::get<3>(k), a.first,
                   a.second / static_cast<double>(a.first)});
  return out;
}

static std::string fmt(double v, int prec = 2) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}
static std::string num(double v) {
  if (std::isnan(v)) return "nan";  // never "-nan"
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

namespace {

// The per-episode CSV's columns, declared once (the header, the writer and the reader read this
// list): a name, how a record writes it, and how its text is read back. Every episodes CSV has the
// first kCsvBaseFields; a file written before the later ones existed stops earlier.
struct CsvColumn {
  std::string name;
  std::function<std::string(const EpisodeRecord&)> write;
  std::function<void(EpisodeRecord&, const std::string&)> read;
};
constexpr std::size_t kCsvBaseFields = 9;  // policy .. cause

template <class T>
CsvColumn column(const char* name, T EpisodeRecord::*f);
template <>
CsvColumn column(const char* name, std::string EpisodeRecord::*f) {
  return {name, [f](const EpisodeRecord& r) { return r.*f; },
          [f](EpisodeRecord& r, const std::string& x) { r.*f = x; }};
}
template <>
CsvColumn column(const char* name, int64_t EpisodeRecord::*f) {
  return {name, [f](const EpisodeRecord& r) { return std::to_string(r.*f); },
          [f](EpisodeRecord& r, const std::string& x) { r.*f = std::stoll(x); }};
}
template <>
CsvColumn column(const char* name, double EpisodeRecord::*f) {
  return {name, [f](const EpisodeRecord& r) { return num(r.*f); },
          [f](EpisodeRecord& r, const std::string& x) { r.*f = std::stod(x); }};
}
template <>
CsvColumn column(const char* name, bool EpisodeRecord::*f) {
  return {name, [f](const EpisodeRecord& r) { return std::string(r.*f ? "1" : "0"); },
          [f](EpisodeRecord& r, const std::string& x) { r.*f = x == "1"; }};
}

const std::vector<CsvColumn>& csv_columns() {
  using R = EpisodeRecord;
  static const std::vector<CsvColumn> c = [] {
    std::vector<CsvColumn> v = {
        column("policy", &R::policy),
        column("protocol", &R::protocol),
        column("episode", static_cast<int64_t R::*>(&R::index)),
        column("actuator", static_cast<std::string R::*>(&R::actuator)),
        column("lam_bar", static_cast<double R::*>(&R::lam_bar)),
        column("mpe", static_cast<double R::*>(&R::mpe)),
        column("maxpe", static_cast<double R::*>(&R::maxpe)),
        // derived from the cause (a record has no flag of its own); read back through the cause
        {"diverged", [](const R& r) { return std::string(r.diverged() ? "1" : "0"); },
         [](R&, const std::string&) {}},
        column("cause", static_cast<std::string R::*>(&R::cause)),
        column("departed", static_cast<bool R::*>(&R::departed)),
        column("length", static_cast<int64_t R::*>(&R::length))};
#define HYPERRL_X(name) v.push_back(column(#name, static_cast<double R::*>(&R::name)));
    HYPERRL_EPISODE_DIAGNOSTICS(HYPERRL_X)
#undef HYPERRL_X
    return v;
  }();
  return c;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
  if (!line.empty() && line.back() == ',') f.emplace_back();
  return f;
}

}  // namespace

std::string episodes_csv(const std::vector<EpisodeRecord>& records) {
  std::ostringstream o;
  const std::vector<CsvColumn>& cols = csv_columns();
  for (std::size_t j = 0; j < cols.size(); ++j) o << (j ? "," : "") << cols[j].name;
  o << '\n';
  for (const auto& r : records) {
    for (std::size_t j = 0; j < cols.size(); ++j) o << (j ? "," : "") << cols[j].write(r);
    o << '\n';
  }
  return o.str();
}

std::vector<EpisodeRecord> parse_episodes_csv(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  std::vector<EpisodeRecord> out;
  int lineno = 0;
  std::size_t fields = 0;
  const std::vector<CsvColumn>& cols = csv_columns();
  while (std::getline(in, line)) {
    ++lineno;
    if (lineno == 1) {
      if (line.rfind("policy,protocol,episode", 0) != 0)
        throw Error(name + ": line 1: not a hyperrl episodes CSV (unexpected header)");
      // a prefix of today's columns: a CSV written before the later diagnostics existed
      const std::vector<std::string> h = split_csv(line);
      bool prefix = h.size() >= kCsvBaseFields && h.size() <= cols.size() &&
                    h.size() != kCsvBaseFields + 1;  // departed without length
      for (std::size_t j = 0; prefix && j < h.size(); ++j) prefix = h[j] == cols[j].name;
      if (!prefix) throw Error(name + ": line 1: unknown episodes CSV header '" + line + "'");
      fields = h.size();
      continue;
    }
    if (line.empty()) continue;
    const std::vector<std::string> f = split_csv(line);
    if (f.size() != fields)
      throw Error(name + ": line " + std::to_string(lineno) + ": expected " +
                  std::to_string(fields) + " fields, got " + std::to_string(f.size()));
    try {
      EpisodeRecord r;
      for (std::size_t j = 0; j < fields; ++j) cols[j].read(r, f[j]);
      out.push_back(r);
    } catch (const std::exception&) {
      throw Error(name + ": line " + std::to_string(lineno) + ": malformed number");
    }
  }
  return out;
}

// Policies in the paper's variant order (then others by name), actuators in the paper's order.
static std::vector<std::string> policies_of(const std::map<SummaryKey, Summary>& s) {
  std::vector<std::string> p;
  for (const auto& [k, v] : s)
    if (std::find(p.begin(), p.end(), std::get<0>(k)) == p.end()) p.push_back(std::get<0>(k));
  sort_paper_order(p);
  return p;
}
static std::vector<std::string> actuators_of(const std::map<SummaryKey, Summary>& s) {
  const std::vector<std::string> order = {"right_aileron", "left_aileron", "rudder", "none"};
  std::set<std::string> seen;
  for (const auto& [k, v] : s) seen.insert(std::get<2>(k));
  std::vector<std::string> out;
  for (const auto& a : order)
    if (seen.count(a)) out.push_back(a);
  for (const auto& a : seen)
    if (std::find(order.begin(), order.end(), a) == order.end()) out.push_back(a);
  return out;
}
// "e/a/r" of three values scaled by k (the smoothness cells: °/s and %)
static std::string triple(const double v[3], double k, int prec) {
  return fmt(v[0] * k, prec) + "/" + fmt(v[1] * k, prec) + "/" + fmt(v[2] * k, prec);
}
static std::string smoothness_cells(const Summary& x) {
  return triple(x.rate_rms, 180.0 / M_PI, 1) + " | " + triple(x.hf_share, 100.0, 0);
}

static const Summary* find(const std::map<SummaryKey, Summary>& s, const std::string& p,
                           const std::string& proto, const std::string& a) {
  auto it = s.find({p, proto, a});
  return it == s.end() ? nullptr : &it->second;
}

std::string table1_markdown(const std::map<SummaryKey, Summary>& s) {
  std::ostringstream o;
  bool failures = s.empty();  // an empty summary still gets the header
  for (const auto& [k, v] : s) failures = failures || std::get<1>(k) != "nominal";
  if (failures)
    o << "| policy | actuator | static MPE | static MaxPE | static WC | static SD | static div. "
         "| static dep. | static gnd | static rate E/A/R °/s | static HF E/A/R % | flutter MPE "
         "| flutter MaxPE | flutter WC | flutter SD | flutter div. | flutter dep. | flutter gnd "
         "| flutter rate E/A/R °/s | flutter HF E/A/R % |\n"
         "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
         "---:|---:|\n";
  for (const auto& p : policies_of(s)) {
    for (const auto& a : actuators_of(s)) {
      const Summary* st = find(s, p, "static", a);
      const Summary* fl = find(s, p, "flutter", a);
      if (!st && !fl) continue;
      o << "| " << p << " | " << a;
      for (const Summary* x : {st, fl}) {
        if (!x)
          o << " | – | – | – | – | – | – | – | – | –";
        else
          o << " | " << fmt(x->mpe_mean) << " | " << fmt(x->maxpe_mean) << " | "
            << fmt(x->maxpe_worst) << " | " << fmt(x->maxpe_sd) << " | " << x->divergences << " | "
            << x->departures << " | " << x->ground << " | " << smoothness_cells(*x);
      }
      o << " |\n";
    }
  }
  // Nominal episodes (no failure) in a table of their own.
  bool nominal = false;
  for (const auto& [k, v] : s) nominal = nominal || std::get<1>(k) == "nominal";
  if (nominal) {
    o << (failures ? "\n" : "")
      << "| policy | nominal MPE | nominal MaxPE | nominal WC | nominal SD | nominal div. "
         "| nominal dep. | nominal gnd | nominal rate E/A/R °/s | nominal HF E/A/R % |\n"
      << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const auto& p : policies_of(s))
      if (const Summary* x = find(s, p, "nominal", "none"))
        o << "| " << p << " | " << fmt(x->mpe_mean) << " | " << fmt(x->maxpe_mean) << " | "
          << fmt(x->maxpe_worst) << " | " << fmt(x->maxpe_sd) << " | " << x->divergences << " | "
          << x->departures << " | " << x->ground << " | " << smoothness_cells(*x) << " |\n";
  }
  return o.str();
}

std::string table1_csv(const std::map<SummaryKey, Summary>& s) {
  std::ostringstream o;
  o << "policy,protocol,actuator,episodes,mpe_mean,maxpe_mean,maxpe_worst,maxpe_sd,divergences,"
       "departures,ground,rate_rms_e,rate_rms_a,rate_rms_r,hf_share_e,hf_share_a,hf_share_r\n";
  for (const auto& [k, v] : s) {
    o << std::get<0>(k) << ',' << std::get<1>(k) << ',' << std::get<2>(k) << ',' << v.episodes
      << ',' << num(v.mpe_mean) << ',' << num(v.maxpe_mean) << ',' << num(v.maxpe_worst) << ','
      << num(v.maxpe_sd) << ',' << v.divergences << ',' << v.departures << ',' << v.ground;
    for (int j = 0; j < 3; ++j) o << ',' << num(v.rate_rms[j]);
    for (int j = 0; j < 3; ++j) o << ',' << num(v.hf_share[j]);
    o << '\n';
  }
  return o.str();
}

std::string deflection_csv(const std::vector<DeflectionPoint>& points) {
  std::ostringstream o;
  o << "policy,protocol,actuator,lam_bar,episodes,maxpe_mean\n";
  for (const auto& d : points)
    o << d.policy << ',' << d.protocol << ',' << d.actuator << ',' << num(d.lam_bar) << ','
      << d.episodes << ',' << num(d.maxpe_mean) << '\n';
  return o.str();
}

std::string variant_of(const std::string& label) {
  static const std::regex seed_suffix("^(.*)_s[0-9]+$");
  std::smatch m;
  return std::regex_match(label, m, seed_suffix) ? m[1].str() : label;
}

void sort_paper_order(std::vector<std::string>& labels) {
  static const std::vector<std::string> paper = {
      "mlp", "film", "film_hc", "lora8", "lora16", "lora16_hc", "lora32", "lora48", "lora64"};
  auto rank = [](const std::string& label) {
    return std::find(paper.begin(), paper.end(), variant_of(label)) - paper.begin();
  };
  std::stable_sort(labels.begin(), labels.end(),
                   [&](const std::string& a, const std::string& b) { return rank(a) < rank(b); });
}

double Spread::mean() const {
  double t = 0;
  for (double x : v) t += x;
  return v.empty() ? std::nan("") : t / static_cast<double>(v.size());
}

std::string Spread::md(int prec) const {
  if (v.empty()) return "–";
  std::string s = fmt(mean(), prec);
  if (v.size() > 1) {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    s += " [" + fmt(*lo, prec) + "–" + fmt(*hi, prec) + "]";
  }
  return s;
}

std::vector<EpisodeRecord> pool_seeds(const std::vector<EpisodeRecord>& records) {
  std::vector<EpisodeRecord> out = records;
  for (auto& r : out) r.policy = variant_of(r.policy);
  return out;
}

namespace {
// Per variant: the runs (seeds) in first-seen order, each run's all-actuator MaxPE mean per
// protocol (NaN where the run has no such episodes), and all runs' divergences.
struct SeedRows {
  std::vector<std::string> variants;
  std::map<std::string, std::vector<std::string>> runs;
  std::map<std::pair<std::string, std::string>, double> maxpe;  // (run, protocol) -> mean MaxPE
  std::map<std::string, int64_t> divergences;                   // variant -> count
};
SeedRows seed_rows(const std::vector<EpisodeRecord>& records) {
  SeedRows s;
  std::map<std::pair<std::string, std::string>, std::pair<int64_t, double>> acc;
  for (const auto& r : records) {
    const std::string v = variant_of(r.policy);
    if (!s.runs.count(v)) s.variants.push_back(v);
    auto& rs = s.runs[v];
    if (std::find(rs.begin(), rs.end(), r.policy) == rs.end()) rs.push_back(r.policy);
    auto& a = acc[{r.policy, r.protocol}];
    a.first += 1;
    a.second += r.maxpe;
    s.divergences[v] += r.diverged() ? 1 : 0;
  }
  for (const auto& [k, a] : acc) s.maxpe[k] = a.second / static_cast<double>(a.first);
  sort_paper_order(s.variants);
  return s;
}
// The all-actuator MaxPE of each run of `variant` that has the protocol.
Spread protocol_stat(const SeedRows& s, const std::string& variant, const std::string& protocol) {
  Spread st;
  for (const auto& run : s.runs.at(variant)) {
    auto it = s.maxpe.find({run, protocol});
    if (it != s.maxpe.end()) st.v.push_back(it->second);
  }
  return st;
}
}  // namespace

std::string seed_spread_markdown(const std::vector<EpisodeRecord>& records) {
  const SeedRows s = seed_rows(records);
  std::ostringstream o;
  o << "| variant | seeds | static MaxPE (all actuators) | flutter MaxPE (all actuators) | static "
       "MaxPE per seed "
       "| flutter MaxPE per seed | divergences (all protocols) |\n"
       "|---|---:|---:|---:|---|---|---:|\n";
  for (const auto& v : s.variants) {
    const Spread st = protocol_stat(s, v, "static"), fl = protocol_stat(s, v, "flutter");
    auto list = [](const Spread& x) {
      std::string t;
      for (double y : x.v) t += (t.empty() ? "" : ", ") + fmt(y);
      return t.empty() ? std::string("–") : t;
    };
    o << "| " << v << " | " << s.runs.at(v).size() << " | " << fmt(st.mean()) << " | "
      << fmt(fl.mean()) << " | " << list(st) << " | " << list(fl) << " | " << s.divergences.at(v)
      << " |\n";
  }
  return o.str();
}

std::string seed_spread_csv(const std::vector<EpisodeRecord>& records) {
  const SeedRows s = seed_rows(records);
  std::ostringstream o;
  o << "variant,run,static_maxpe,flutter_maxpe\n";
  for (const auto& v : s.variants)
    for (const auto& run : s.runs.at(v)) {
      auto get = [&](const char* p) {
        auto it = s.maxpe.find({run, p});
        return it == s.maxpe.end() ? std::string() : num(it->second);
      };
      o << v << ',' << run << ',' << get("static") << ',' << get("flutter") << '\n';
    }
  return o.str();
}

int64_t worst_case(const std::vector<EpisodeRecord>& records, const std::string& policy,
                   const std::string& protocol) {
  int64_t best = -1;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const auto& r = records[i];
    if (r.policy != policy || r.protocol != protocol) continue;
    if (best < 0 || r.maxpe > records[static_cast<std::size_t>(best)].maxpe)
      best = static_cast<int64_t>(i);
  }
  return best;
}

}  // namespace hyperrl::eval
