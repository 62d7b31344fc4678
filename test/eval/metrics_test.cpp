// eval metrics: Table I aggregation and formatting on a hand-computed fixture.
#include "hyperrl/eval/metrics.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <sstream>

#include "hyperrl/core/error.h"
#include "hyperrl/eval/report.h"

using namespace hyperrl::eval;

namespace {
std::vector<EpisodeRecord> fixture() {
  const std::string path = std::string(HYPERRL_SOURCE_DIR) + "/test/data/eval/episodes_small.csv";
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_episodes_csv(ss.str(), path);
}
}  // namespace

TEST_CASE("eval: Table I numbers from the fixture", "[eval]") {
  const auto recs = fixture();
  REQUIRE(recs.size() == 12);
  const auto s = summarise(recs);
  const Summary& mf = s.at({"mlp", "flutter", "rudder"});
  CHECK(mf.episodes == 2);
  CHECK(mf.mpe_mean == Approx(6.5));
  CHECK(mf.maxpe_mean == Approx(40.0));
  CHECK(mf.maxpe_worst == 60.0);
  CHECK(mf.maxpe_sd == Approx(28.284271247461902));  // statistics.stdev([60, 20])
  CHECK(mf.divergences == 1);
  const Summary& ms = s.at({"mlp", "static", "rudder"});
  CHECK(ms.maxpe_sd == Approx(2.8284271247461903));
  CHECK(s.at({"film_hc", "flutter", "right_aileron"}).maxpe_sd == 0.0);  // one episode
}

TEST_CASE("eval: Table I Markdown layout", "[eval]") {
  std::vector<EpisodeRecord> recs = fixture();
  // smoothness of mlp's two static rudder episodes (episodes without the columns read NaN: "–")
  int seen = 0;
  for (EpisodeRecord& r : recs)
    if (r.policy == "mlp" && r.protocol == "static" && r.actuator == "rudder") {
      const bool first = seen++ == 0;
      r.rate_rms_e = 0.1, r.rate_rms_a = first ? 0.2 : 0.4, r.rate_rms_r = 0.5;
      r.hf_share_e = 0.25, r.hf_share_a = first ? 0.5 : 0.1, r.hf_share_r = 0.0;
    }
  REQUIRE(seen == 2);
  const std::map<SummaryKey, Summary> sum = summarise(recs);
  const Summary& mr = sum.at({"mlp", "static", "rudder"});
  CHECK(mr.rate_rms[1] == Approx(0.3));
  CHECK(mr.hf_share[1] == Approx(0.3));
  const std::string md = table1_markdown(sum);
  std::istringstream in(md);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  REQUIRE(lines.size() == 6);  // header, rule, 2 policies × 2 actuators, in the paper's order
  CHECK(
      lines[4] ==
      "| film_hc | right_aileron | 0.50 | 4.00 | 4.00 | 0.00 | 0 | 0 | 0 | –/–/– | –/–/– | 1.25 | "
      "5.50 | 5.50 | 0.00 | 0 | 0 | 0 | –/–/– | –/–/– |");
  CHECK(
      lines[3] ==
      "| mlp | rudder | 2.50 | 12.00 | 14.00 | 2.83 | 0 | 0 | 0 | 5.7/17.2/28.6 | 25/30/0 | 6.50 | "
      "40.00 | 60.00 | 28.28 | 1 | 0 | 0 | –/–/– | –/–/– |");
}

TEST_CASE("eval: departures and ground contacts are counted apart from divergences", "[eval]") {
  std::vector<EpisodeRecord> recs = fixture();
  // the fixture (9-column CSV) has no diagnostics: flags false, values NaN
  CHECK_FALSE(recs[0].departed);
  CHECK(std::isnan(recs[0].min_airspeed));
  recs[0].departed = true;  // mlp static right_aileron
  recs[1].departed = true;
  recs[1].cause = "ground";
  const auto s = summarise(recs);
  const Summary& x = s.at({recs[0].policy, recs[0].protocol, recs[0].actuator});
  const Summary& y = s.at({recs[1].policy, recs[1].protocol, recs[1].actuator});
  if (&x == &y) {
    CHECK(x.departures == 2);
    CHECK(x.ground == 1);
  } else {
    CHECK(x.departures == 1);
    CHECK(y.departures == 1);
    CHECK(x.ground + y.ground == 1);
  }
  int64_t div = 0;
  for (const auto& [k, v] : s) div += v.divergences;
  CHECK(div == 1);  // a ground contact is not a divergence
}

TEST_CASE("eval: a divergence without a finite step is counted, never scored 0", "[eval]") {
  EpisodeRecord r;
  r.policy = "mlp";
  r.protocol = "nominal";
  r.actuator = "none";
  std::vector<EpisodeRecord> recs;
  for (double e : {3.0, 5.0}) {
    r.mpe = e / 2;
    r.maxpe = e;
    recs.push_back(r);
  }
  hyperrl::env::EpisodeInfo info;  // diverged on its first step: no path error
  info.cause = "bounds";
  info.mpe = info.maxpe = NAN;
  info.actuator = "none";
  recs.push_back(record_of(info, "mlp", "nominal"));
  CHECK(recs.back().diverged());
  const auto all = summarise(recs);
  const Summary& s = all.at({"mlp", "nominal", "none"});
  CHECK(s.episodes == 3);
  CHECK(s.divergences == 1);
  CHECK(s.maxpe_mean == Approx(4.0));  // (3 + 5) / 2, not (3 + 5 + 0) / 3
  CHECK(s.mpe_mean == Approx(2.0));
  CHECK(s.maxpe_worst == 5.0);
  CHECK(s.maxpe_sd == Approx(std::sqrt(2.0)));
  CHECK(episodes_csv(recs).find(",nan,nan,1,bounds,") != std::string::npos);
}

TEST_CASE("eval: nominal episodes get a table of their own", "[eval]") {
  std::vector<EpisodeRecord> recs = fixture();
  EpisodeRecord n;
  n.policy = "mlp";
  n.protocol = "nominal";
  n.actuator = "none";
  for (double e : {3.0, 5.0}) {
    n.mpe = e / 2;
    n.maxpe = e;
    recs.push_back(n);
  }
  const std::string md = table1_markdown(summarise(recs));
  CHECK(md.find(
            "| policy | nominal MPE | nominal MaxPE | nominal WC | nominal SD | nominal div. |") !=
        std::string::npos);
  CHECK(md.find("| mlp | 2.00 | 4.00 | 5.00 | 1.41 | 0 |") != std::string::npos);
  CHECK(table1_markdown(summarise(fixture())).find("nominal") == std::string::npos);
  std::vector<EpisodeRecord> only(recs.end() - 2, recs.end());
  CHECK(table1_markdown(summarise(only)).rfind("| policy | nominal MPE", 0) ==
        0);  // no empty Table I
}

TEST_CASE("eval: the report pools only sets that match, and says when a run has no episodes",
          "[eval]") {
  auto facts = [](const std::string& label) {
    RunFacts f;
    f.label = label;
    f.variant = variant_of(label);
    f.architecture = f.kind = "mlp";
    return f;
  };
  std::vector<EpisodeRecord> recs;
  for (const auto& r : fixture())
    if (r.policy == "mlp")
      for (const char* run : {"mlp_s1", "mlp_s2"}) {
        EpisodeRecord x = r;
        x.policy = run;
        recs.push_back(x);
      }
  const std::vector<RunFacts> runs = {facts("mlp_s1"), facts("mlp_s2"), facts("film_s1")};
  const Report rep = make_report(runs, recs);
  REQUIRE(rep.warnings.size() == 1);
  CHECK(rep.warnings[0] == "run 'film_s1' has no episodes in the --eval directories");
  CHECK(rep.table1_md.find("| mlp | rudder | 2.50 | 12.00 | 14.00 |") != std::string::npos);
  // Records of runs not given are left out.
  CHECK(make_report({facts("mlp_s1")}, recs).seeds_csv.find("mlp_s2") == std::string::npos);

  auto twice = recs;
  twice.push_back(recs.front());
  CHECK_THROWS_WITH(
      make_report(runs, twice),
      "report: mlp_s1 static episode 0 appears twice (the same run in two --eval directories?)");
  auto fewer = recs;
  fewer.erase(fewer.begin() + 1);  // mlp_s2's static episode 0
  CHECK_THROWS_WITH(
      make_report(runs, fewer),
      "report: seeds of 'mlp' were evaluated on different static sets (mlp_s1: 3 episodes, "
      "mlp_s2: 2); evaluate them together with one --episodes/--seed");
}

TEST_CASE("eval: per-episode CSV round trip and malformed input", "[eval]") {
  const auto recs = fixture();
  const auto back = parse_episodes_csv(episodes_csv(recs), "x.csv");
  REQUIRE(back.size() == recs.size());
  CHECK(back[3].maxpe == 60.0);
  CHECK(back[3].diverged());
  CHECK(std::isnan(back[3].along_slope));
  CHECK_THROWS_WITH(parse_episodes_csv("policy,protocol,episode\nmlp,static\n", "bad.csv"),
                    "bad.csv: line 1: unknown episodes CSV header 'policy,protocol,episode'");
  CHECK_THROWS_WITH(
      parse_episodes_csv(
          "policy,protocol,episode,actuator,lam_bar,mpe,maxpe,diverged,cause\nmlp,static\n",
          "old.csv"),
      "old.csv: line 2: expected 9 fields, got 2");
  // the flight diagnostics survive the round trip (each a distinct value, exact in binary)
  auto d = recs;
  d[2].departed = true;
  d[2].length = 812;
  double v = 0.125;
#define HYPERRL_X(name) d[2].name = (v += 1.25);
  HYPERRL_EPISODE_DIAGNOSTICS(HYPERRL_X)
#undef HYPERRL_X
  const auto e = parse_episodes_csv(episodes_csv(d), "y.csv");
  CHECK(e[2].departed);
  CHECK(e[2].length == 812);
#define HYPERRL_X(name) CHECK(e[2].name == d[2].name);
  HYPERRL_EPISODE_DIAGNOSTICS(HYPERRL_X)
#undef HYPERRL_X
  CHECK_FALSE(e[1].departed);
  // a CSV written before the smoothness columns (22 columns, up to delay_s) still reads, those
  // unknown; a header that is not a prefix of today's does not
  std::string cut;
  std::istringstream lines(episodes_csv(d));
  for (std::string l; std::getline(lines, l);) {
    std::size_t at = 0;
    for (int k = 0; k < 22; ++k) at = l.find(',', at) + 1;
    cut += l.substr(0, at - 1) + "\n";
  }
  REQUIRE(cut.rfind("policy,protocol,episode,actuator,lam_bar,mpe,maxpe,diverged,cause,departed,"
                    "length,min_airspeed,max_alpha,max_along,max_cross,max_vertical,peak_tailwind,"
                    "min_throttle,along_slope,mean_excess,mean_along,delay_s\n",
                    0) == 0);
  const auto o = parse_episodes_csv(cut, "v3.csv");
  REQUIRE(o.size() == d.size());
  CHECK(o[2].delay_s == d[2].delay_s);
  CHECK(std::isnan(o[2].rate_rms_e));
  CHECK(std::isnan(o[2].hf_share_r));
  CHECK_THROWS_WITH(parse_episodes_csv("policy,protocol,episode,actuator,lam_bar,mpe,maxpe,"
                                       "diverged,cause,departed,length,max_alpha\n",
                                       "swapped.csv"),
                    Catch::Contains("unknown episodes CSV header"));
}

TEST_CASE("eval: worst-case episode and Fig. 2 points", "[eval]") {
  const auto recs = fixture();
  CHECK(worst_case(recs, "mlp", "flutter") == 3);
  CHECK(worst_case(recs, "film_hc", "flutter") == 10);
  CHECK(worst_case(recs, "nobody", "flutter") == -1);
  const auto pts = maxpe_by_deflection(recs);
  bool found = false;
  for (const auto& p : pts)
    if (p.policy == "mlp" && p.protocol == "flutter" && p.actuator == "rudder" &&
        p.lam_bar == 0.5) {
      CHECK(p.episodes == 2);
      CHECK(p.maxpe_mean == Approx(40.0));
      found = true;
    }
  CHECK(found);
}

TEST_CASE("eval: seeds pool into one Table I row per variant, with the seed spread", "[eval]") {
  // Two seeds of "mlp" on the same set: seed 2 has every MaxPE doubled and no divergence.
  std::vector<EpisodeRecord> recs;
  for (const auto& r : fixture()) {
    if (r.policy != "mlp") continue;
    EpisodeRecord a = r, b = r;
    a.policy = "mlp_s1";
    b.policy = "mlp_s2";
    b.maxpe *= 2.0;
    if (b.diverged()) b.cause = "time_limit";  // no divergence
    recs.push_back(a);
    recs.push_back(b);
  }
  CHECK(variant_of("lora16_hc_s12") == "lora16_hc");
  CHECK(variant_of("lora16_hc") == "lora16_hc");
  CHECK(variant_of("mlp_sx") == "mlp_sx");
  const auto s = summarise(pool_seeds(recs));
  REQUIRE(s.size() == 4);  // mlp × {static, flutter} × {rudder, right_aileron}
  const Summary& f = s.at({"mlp", "flutter", "rudder"});
  CHECK(f.episodes == 4);
  CHECK(f.maxpe_mean == Approx(60.0));  // mean of seed means 40 and 80
  CHECK(f.maxpe_worst == 120.0);        // worst over both seeds
  CHECK(f.divergences == 1);
  // Seed spread: all-actuator mean MaxPE per seed. Seed 1 static (10+14+5)/3, flutter
  // (60+20+6.5)/3.
  const std::string md = seed_spread_markdown(recs);
  CHECK(md.find("| mlp | 2 | 14.50 | 43.25 | 9.67, 19.33 | 28.83, 57.67 | 1 |") !=
        std::string::npos);
  CHECK(seed_spread_csv(recs) ==
        "variant,run,static_maxpe,flutter_maxpe\n"
        "mlp,mlp_s1,9.6666666666666661,28.833333333333332\n"
        "mlp,mlp_s2,19.333333333333332,57.666666666666664\n");
}
