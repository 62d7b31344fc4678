// Bootstrap intervals against cases with a known answer: coverage of a normal mean at the nominal
// rate, the seed level that an episode-only bootstrap misses, closed-form quantiles and SDs, and
// paired differences that are exact by construction.
#include "hyperrl/eval/stats.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "hyperrl/core/error.h"
#include "hyperrl/eval/study.h"

using namespace hyperrl::eval;

namespace {
Grid grid(std::size_t seeds, std::size_t episodes, std::vector<double> v) {
  return Grid{seeds, episodes, std::move(v)};
}
bool covers(const Estimate& e, double truth) { return e.lo <= truth && truth <= e.hi; }
}  // namespace

TEST_CASE("stats: quantile and SD match closed forms", "[eval]") {
  std::vector<double> v{1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  // type 7 (numpy's default): h = 9 · 0.99 = 8.91 → 9 + 0.91 · (10 − 9)
  CHECK(Statistic{StatKind::quantile, 0.99}(v) == Approx(9.91).epsilon(1e-12));
  CHECK(Statistic{StatKind::quantile, 0.5}(v) == Approx(5.5).epsilon(1e-12));
  std::vector<double> w{2, 4, 4, 4, 5, 5, 7, 9};  // Σ(x − 5)² = 32, n − 1 = 7
  CHECK(Statistic{StatKind::sd}(w) == Approx(std::sqrt(32.0 / 7.0)).epsilon(1e-12));
  CHECK(Statistic{StatKind::mean}(w) == Approx(5.0).epsilon(1e-12));
}

TEST_CASE("stats: the interval of a normal mean covers it at about the nominal rate", "[eval]") {
  // 400 independent samples of 40 draws of N(1, 2²); a 95 % percentile interval from 500
  // resamples. The binomial SD of the rate is 0.011; the percentile interval at n = 40 runs a
  // little under its level (≈ 0.94).
  std::mt19937_64 gen(7);
  std::normal_distribution<double> nd(1.0, 2.0);
  BootstrapOptions o;
  o.resamples = 500;
  int hit = 0;
  const int reps = 400;
  for (int r = 0; r < reps; ++r) {
    std::vector<double> v(40);
    for (auto& x : v) x = nd(gen);
    o.seed = 1000 + static_cast<std::uint64_t>(r);
    hit += covers(bootstrap(grid(1, 40, v), Statistic{}, o), 1.0);
  }
  const double rate = static_cast<double>(hit) / reps;
  CHECK(rate > 0.90);
  CHECK(rate < 0.985);
}

TEST_CASE("stats: resampling seeds is what covers a seed effect", "[eval]") {
  // x[s][k] = 1 + a_s + e_sk, a_s ~ N(0, 1) per training seed, e ~ N(0, 1): the variant's true
  // mean is 1, and 6 seeds carry most of the uncertainty (SE ≈ 0.42; episodes alone ≈ 0.075).
  std::mt19937_64 gen(11);
  std::normal_distribution<double> nd(0.0, 1.0);
  BootstrapOptions both, ep_only;
  both.resamples = ep_only.resamples = 400;
  ep_only.resample_seeds = false;
  int hit_both = 0, hit_ep = 0;
  const int reps = 300;
  for (int r = 0; r < reps; ++r) {
    Grid g{6, 30, std::vector<double>(180)};
    for (std::size_t s = 0; s < 6; ++s) {
      const double a = nd(gen);
      for (std::size_t k = 0; k < 30; ++k) g.v[s * 30 + k] = 1.0 + a + nd(gen);
    }
    both.seed = ep_only.seed = 50 + static_cast<std::uint64_t>(r);
    hit_both += covers(bootstrap(g, Statistic{}, both), 1.0);
    hit_ep += covers(bootstrap(g, Statistic{}, ep_only), 1.0);
  }
  // with 6 clusters the percentile interval is short of t₅'s (expected ≈ 0.87); episodes alone ≈
  // 0.3
  CHECK(static_cast<double>(hit_both) / reps > 0.80);
  CHECK(static_cast<double>(hit_ep) / reps < 0.45);
}

TEST_CASE("stats: paired differences on a hand-made fixture", "[eval]") {
  // b is noise; a = b + 1 episode by episode: every joint resample of the columns gives exactly 1
  std::mt19937_64 gen(3);
  std::normal_distribution<double> nd(10.0, 5.0);
  std::vector<double> vb(3 * 50), va(3 * 50);
  for (std::size_t i = 0; i < vb.size(); ++i) {
    vb[i] = nd(gen);
    va[i] = vb[i] + 1.0;
  }
  const Grid a = grid(3, 50, va), b = grid(3, 50, vb);
  const Estimate paired = bootstrap_difference(a, b, Statistic{}, /*same_seeds=*/true);
  CHECK(paired.value == Approx(1.0).epsilon(1e-12));
  CHECK(paired.lo == Approx(1.0).epsilon(1e-9));
  CHECK(paired.hi == Approx(1.0).epsilon(1e-9));
  // rows drawn apart (two variants): the seed-to-seed scatter of b enters, the interval widens
  const Estimate unpaired_rows = bootstrap_difference(a, b, Statistic{}, /*same_seeds=*/false);
  CHECK(unpaired_rows.value == Approx(1.0).epsilon(1e-12));
  CHECK(unpaired_rows.hi - unpaired_rows.lo > 0.1);
  CHECK(covers(unpaired_rows, 1.0));

  // a hand-computed difference of means and of the largest value (q = 1)
  const Grid c = grid(1, 4, {1, 2, 3, 10}), d = grid(1, 4, {2, 2, 2, 2});
  CHECK(bootstrap_difference(c, d, Statistic{}, true).value == Approx(2.0));
  CHECK(bootstrap_difference(c, d, Statistic{StatKind::quantile, 1.0}, true).value == Approx(8.0));

  CHECK_THROWS_AS(bootstrap_difference(c, grid(1, 3, {1, 2, 3}), Statistic{}, true),
                  hyperrl::Error);
  CHECK_THROWS_AS(
      bootstrap_difference(a, grid(1, 50, std::vector<double>(50, 0.0)), Statistic{}, true),
      hyperrl::Error);
}

TEST_CASE("stats: intervals are reproducible and several statistics share one draw", "[eval]") {
  std::vector<double> v;
  for (int i = 0; i < 200; ++i) v.push_back(std::sin(0.37 * i) * 3.0 + 0.01 * i);
  const Grid g = grid(2, 100, v);
  const std::vector<Statistic> fs{{StatKind::mean}, {StatKind::sd}, {StatKind::quantile, 0.99}};
  const auto x = bootstrap(g, fs), y = bootstrap(g, fs);
  for (std::size_t j = 0; j < fs.size(); ++j) {
    CHECK(x[j].lo == y[j].lo);
    CHECK(x[j].hi == y[j].hi);
    CHECK(x[j].lo <= x[j].value);
    CHECK(x[j].value <= x[j].hi);
    CHECK(x[j].value == bootstrap(g, fs[j]).value);
  }
  BootstrapOptions bad;
  bad.level = 1.5;
  CHECK_THROWS_AS(bootstrap(g, Statistic{}, bad), hyperrl::Error);
  const Estimate none = bootstrap(Grid{}, Statistic{});
  CHECK(std::isnan(none.value));
}

TEST_CASE("stats: verdicts and the seeds that would separate an effect", "[eval]") {
  CHECK(verdict({1.0, 0.2, 1.8}, +1) == Verdict::reproduced);
  CHECK(verdict({1.0, 0.2, 1.8}, -1) == Verdict::refuted);
  CHECK(verdict({0.3, -0.5, 1.1}, +1) == Verdict::not_separable);
  // h = 0.8, h_ep = 0.1, d = 0.3: n = 3 (0.64 − 0.01) / (0.09 − 0.01) = 23.6 → 24
  CHECK(seeds_to_separate({0.3, -0.5, 1.1}, {0.3, 0.2, 0.4}, 3) == 24);
  // already separated: n = 3 (0.64 − 0.09) / (1 − 0.09) = 1.81 → 2
  CHECK(seeds_to_separate({1.0, 0.2, 1.8}, {1.0, 0.7, 1.3}, 3) == 2);
  // the episode part alone is wider than the effect: seeds cannot separate it
  CHECK(seeds_to_separate({0.5, -0.5, 1.5}, {0.5, -0.1, 1.1}, 3) == -1);
  CHECK(seeds_to_separate({0.0, -0.5, 0.5}, {0.0, -0.1, 0.1}, 3) == -1);
  CHECK(format_estimate({1.234, 0.5, 2.0}) == "1.23 [0.50, 2.00]");
}

TEST_CASE("stats: the study's tables on a hand-made two-variant fixture", "[eval]") {
  // mlp (2 seeds, identical) and film (2 seeds, identical) fly 20 static rudder episodes at
  // λ̄ = ±0.5 and the same 20 nominal ones; film's MaxPE is the MLP's − 2 m on every episode and
  // every failure adds 3 m to the nominal episode of the same index. The seed scatter is 0, so
  // each paired interval is a point.
  std::vector<EpisodeRecord> recs;
  for (const char* run : {"mlp_s1", "mlp_s2", "film_s1", "film_s2"})
    for (int k = 0; k < 20; ++k) {
      const double base = 10.0 + 0.7 * k - (std::string(run).rfind("film", 0) == 0 ? 2.0 : 0.0);
      EpisodeRecord n;
      n.policy = run;
      n.protocol = "nominal";
      n.index = k;
      n.actuator = "none";
      n.maxpe = base;
      n.mpe = base / 4;
      recs.push_back(n);
      EpisodeRecord s = n;
      s.protocol = "static";
      s.actuator = "rudder";
      s.lam_bar = k % 2 ? 0.5 : -0.5;
      s.maxpe = base + 3.0;
      recs.push_back(s);
    }
  const StudyTables t = study_tables(recs, {{"mlp_s1", 5.0}, {"mlp_s2", 5.0}}, {});
  CHECK(t.warnings == std::vector<std::string>{});
  // film − mlp: −2 m on MaxPE, −0.5 m on MPE, with point intervals
  CHECK(t.paired_csv.find("film,mlp,static,rudder,2,2,20,-0.5,-0.5,-0.5,-2,-2,-2,-2,-2,-2") !=
        std::string::npos);
  CHECK(t.paired_csv.find("film,mlp,nominal,none,2,2,20,") != std::string::npos);
  // failure − nominal: +3 m for both λ̄ (10 episodes each)
  CHECK(t.failure_csv.find("mlp,static,rudder,-0.5,2,10,3,3,3") != std::string::npos);
  CHECK(t.failure_csv.find("film,static,rudder,0.5,2,10,3,3,3") != std::string::npos);
  // Table I interval cells: the nominal mean MaxPE of the MLP is 10 + 0.7 · 9.5 = 16.65
  CHECK(t.intervals_csv.find("mlp,nominal,none,2,20,4.1625,") != std::string::npos);
  CHECK(t.intervals_csv.find(",16.65,") != std::string::npos);
  // claim 1 has no flutter episodes here, so no verdict rows but the Table IV line; a flutter set
  // with the same offset gives "reproduced" (film is better by 2 m, the paper's direction)
  CHECK(t.claims_csv.find("reproduced") == std::string::npos);
  for (auto r : std::vector<EpisodeRecord>(recs))
    if (r.protocol == "static") {
      r.protocol = "flutter";
      recs.push_back(r);
    }
  const StudyTables t2 = study_tables(recs, {}, {});
  CHECK(t2.claims_csv.find("1,\"hypernetworks beat the MLP under flutter (rudder)\",film,mlp,"
                           "flutter,rudder,maxpe_mean,-1,-2,-2,-2,reproduced") !=
        std::string::npos);
  CHECK(t2.claims_md.find("| 5 | computational costs |") != std::string::npos);

  // a film seed that flew another failure on an episode is left out, with the reason
  for (auto& r : recs)
    if (r.policy == "film_s2" && r.protocol == "static" && r.index == 3) r.lam_bar = 0.25;
  const StudyTables t3 = study_tables(recs, {}, {});
  bool said = false;
  for (const auto& w : t3.warnings)
    said = said || w.find("film_s2 flew static episode 3") != std::string::npos;
  CHECK(said);
}

TEST_CASE("stats: the paper's selection picks on the validation set, not the reported one",
          "[eval]") {
  // three MLP seeds fly 20 reported static rudder episodes (MaxPE 10 + 0.7 k + offset: s1 0,
  // s2 +1, s3 −1) and 10 validation episodes (offsets s1 +0.5, s2 −1, s3 +2): the validation set
  // picks s2, which is the worst on the reported set, so selection costs 1 m here
  const std::map<std::string, std::pair<double, double>> offset{
      {"mlp_s1", {0.0, 0.5}}, {"mlp_s2", {1.0, -1.0}}, {"mlp_s3", {-1.0, 2.0}}};
  std::vector<EpisodeRecord> reported, validation;
  for (const auto& [run, off] : offset) {
    for (int k = 0; k < 20; ++k) {
      EpisodeRecord r;
      r.policy = run;
      r.protocol = "static";
      r.index = k;
      r.actuator = "rudder";
      r.lam_bar = 0.5;
      r.maxpe = 10.0 + 0.7 * k + off.first;
      r.mpe = r.maxpe / 4;
      reported.push_back(r);
      if (k < 10) {
        r.maxpe = 10.0 + 0.7 * k + off.second;
        validation.push_back(r);
      }
    }
  }
  const Selection s = select_on_validation(reported, validation, {});
  CHECK(s.chosen.at("mlp") == "mlp_s2");
  CHECK(s.warnings.empty());
  // validation mean MaxPE of s2: 10 + 0.7 · 4.5 − 1 = 12.15; the runs' range 12.15–15.15
  CHECK(s.csv.find("mlp,mlp_s2,12.15,12.15,15.15,10,3,static,rudder,20,") != std::string::npos);
  // reported: selected mean MaxPE 16.65 + 1, all runs 16.65; all − selected = −1 exactly on every
  // resample that keeps the three seeds' offsets balanced, and its point estimate is −1
  const auto row = s.csv.substr(s.csv.find("mlp,mlp_s2,"));
  CHECK(row.find(",17.65,") != std::string::npos);
  CHECK(row.find(",16.65,") != std::string::npos);
  CHECK(row.find(",-1,") != std::string::npos);
  // a run without validation episodes, or seeds on different validation sets, is an error
  std::vector<EpisodeRecord> partial;
  for (const auto& r : validation)
    if (r.policy != "mlp_s3") partial.push_back(r);
  CHECK_THROWS_WITH(select_on_validation(reported, partial, {}),
                    Catch::Contains("mlp_s3' has no episodes in the --validation"));
  partial = validation;
  partial.pop_back();
  CHECK_THROWS_WITH(select_on_validation(reported, partial, {}),
                    Catch::Contains("flew different validation sets"));
}
