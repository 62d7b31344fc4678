// Config layer: typed reading, validation with file/line/key/rule/value, overrides, round trip.
#include "hyperrl/config/config.h"

#include <catch2/catch.hpp>

using namespace hyperrl::config;

namespace {
struct Inner {
  double gamma = 0.99;
  std::vector<double> grid = {0.0, 0.5};
  std::string kind = "mlp";
  void visit(Visitor& v) {
    v.field("gamma", gamma, open_closed(0, 1));
    v.field("grid", grid, range(-1, 1));
    v.field("kind", kind, one_of({"mlp", "film", "lora"}));
  }
};
struct Outer {
  int n_envs = 8;
  bool flag = false;
  Inner ppo;
  void visit(Visitor& v) {
    v.field("n_envs", n_envs, positive());
    v.field("flag", flag);
    v.section("ppo", ppo);
    if (v.reading() && ppo.kind == "lora" && n_envs < 2) v.fail("n_envs", "lora needs n_envs >= 2");
  }
};
std::string problems_of(const std::string& yaml, std::vector<std::string> sets = {}) {
  try {
    Document d = Document::parse(yaml, "x.yaml");
    for (auto& s : sets) d.set(s);
    (void)load<Outer>(d);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("config: defaults come from C++ initialisers", "[unit][config]") {
  const Outer o = load<Outer>(Document::parse("{}"));
  CHECK(o.n_envs == 8);
  CHECK(o.ppo.gamma == 0.99);
  CHECK(o.ppo.kind == "mlp");
}

TEST_CASE("config: values are read with their types", "[unit][config]") {
  const Outer o = load<Outer>(Document::parse(
      "n_envs: 3\nflag: true\nppo:\n  gamma: 0.5\n  grid: [-1, 1]\n  kind: film\n"));
  CHECK(o.n_envs == 3);
  CHECK(o.flag);
  CHECK(o.ppo.gamma == 0.5);
  CHECK(o.ppo.grid == std::vector<double>{-1, 1});
  CHECK(o.ppo.kind == "film");
}

TEST_CASE("config: every problem is reported together with file, line, key and value",
          "[unit][config]") {
  const std::string msg =
      problems_of("n_envs: -2\nppo:\n  gamma: 1.2\n  kidn: lora\n  grid: [0, 3]\n");
  CHECK(msg ==
        "x.yaml: 4 problems\n"
        "  n_envs (line 1): must be > 0, got -2\n"
        "  ppo.gamma (line 3): must be in (0, 1], got 1.2\n"
        "  ppo.grid[1] (line 5): must be in [-1, 1], got 3\n"
        "  ppo.kidn (line 4): unknown key; did you mean 'kind'?");
}

TEST_CASE("config: wrong types and bad enum values", "[unit][config]") {
  CHECK(problems_of("n_envs: 2.5\nflag: maybe\n") ==
        "x.yaml: 2 problems\n"
        "  n_envs (line 1): expected an integer, got '2.5'\n"
        "  flag (line 2): expected true or false, got 'maybe'");
  CHECK(problems_of("ppo: {kind: lorra}\n") ==
        "x.yaml: 1 problem\n"
        "  ppo.kind (line 1): must be one of mlp, film, lora; got 'lorra' (did you mean 'lora'?)");
}

TEST_CASE("config: --set overrides go through the same checks", "[unit][config]") {
  CHECK(problems_of("ppo: {gamma: 0.9}\n", {"ppo.gamma=2", "ppo.new_key=1"}) ==
        "x.yaml: 2 problems\n"
        "  ppo.gamma (--set ppo.gamma=2): must be in (0, 1], got 2\n"
        "  ppo.new_key (--set ppo.new_key=1): unknown key");
  Document d = Document::parse("ppo: {gamma: 0.9}\n");
  d.set("ppo.gamma=0.95");
  d.set("n_envs=16");
  const Outer o = load<Outer>(d);
  CHECK(o.ppo.gamma == 0.95);
  CHECK(o.n_envs == 16);
}

TEST_CASE("config: an int field that overflows is an error, not a silent default",
          "[unit][config]") {
  CHECK(problems_of("n_envs: 3000000000\n") ==
        "x.yaml: 1 problem\n  n_envs (line 1): must fit in a 32-bit integer, got 3000000000");
}

TEST_CASE("config: cross-field checks from visit()", "[unit][config]") {
  CHECK(problems_of("n_envs: 1\nppo: {kind: lora}\n") ==
        "x.yaml: 1 problem\n  n_envs (line 1): lora needs n_envs >= 2");
}

TEST_CASE("config: resolved YAML reads back to the same values", "[unit][config]") {
  Outer o;
  o.n_envs = 5;
  o.ppo.gamma = 0.1 + 0.2;  // not representable in short decimal
  o.ppo.grid = {1.0 / 3.0};
  const std::string text = to_yaml(o);
  const Outer back = load<Outer>(Document::parse(text));
  CHECK(back.n_envs == 5);
  CHECK(back.ppo.gamma == o.ppo.gamma);
  CHECK(back.ppo.grid == o.ppo.grid);
}

TEST_CASE("config: strict mode requires every field", "[unit][config]") {
  try {
    (void)load<Outer>(Document::parse("n_envs: 2\nppo:\n  gamma: 0.5\n", "a.yaml"), true);
    FAIL("expected an error");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()) ==
          "a.yaml: 3 problems\n"
          "  flag (line 1): missing (required)\n"
          "  ppo.grid (line 3): missing (required)\n"
          "  ppo.kind (line 3): missing (required)");
  }
}

TEST_CASE("config: did_you_mean", "[unit][config]") {
  CHECK(did_you_mean("lora_rnk", {"kind", "lora_rank", "hyper_critic"}) == "lora_rank");
  CHECK(did_you_mean("zzzzzz", {"kind", "lora_rank"}).empty());
}

TEST_CASE("config: a YAML alias bomb is refused, in a file and in a --set value",
          "[unit][config]") {
  // Twelve levels of nine aliases: 9^12 nodes once expanded, which any walk of the tree would
  // visit. Refused after the first 100 000.
  const auto level = [](int k) {
    std::string s = "[";
    for (int j = 0; j < 9; ++j)
      s += (j ? ", " : "") + (k == 0 ? std::string("l") : "*a" + std::to_string(k - 1));
    return s + "]";
  };
  std::string file;
  for (int k = 0; k < 12; ++k)
    file += "a" + std::to_string(k) + ": &a" + std::to_string(k) + " " + level(k) + "\n";
  file += "run:\n  name: bomb\n";
  CHECK_THROWS_WITH(Document::parse(file, "bomb.yaml"),
                    Catch::Contains("bomb.yaml") && Catch::Contains("expands to more than 100000"));
  std::string flow = "[";
  for (int k = 0; k < 12; ++k) flow += (k ? ", &a" : "&a") + std::to_string(k) + " " + level(k);
  flow += "]";
  Document d = Document::parse("run:\n  name: x\n", "x.yaml");
  CHECK_THROWS_WITH(d.set("model.hidden=" + flow), Catch::Contains("--set model.hidden") &&
                                                       Catch::Contains("expands to more than"));
  // aliases of ordinary size still read
  const Document ok = Document::parse("a: &a [1, 2]\nb: *a\n", "ok.yaml");
  (void)ok;
}

TEST_CASE("first_difference names the first differing key of two resolved configs", "[config]") {
  struct Inner {
    double lr = 3e-4;
    std::vector<double> hidden = {64, 64};
    void visit(Visitor& v) {
      v.field("lr", lr);
      v.field("hidden", hidden);
    }
  };
  struct Outer {
    int seed = 1;
    Inner ppo;
    std::string name = "x";
    void visit(Visitor& v) {
      v.field("seed", seed);
      v.section("ppo", ppo);
      v.field("name", name);
    }
  };
  Outer a, b;
  CHECK(first_difference(to_yaml(a), to_yaml(b)).key.empty());
  b.ppo.lr = 1e-3;
  b.name = "y";  // a later difference is not the first
  Difference d = first_difference(to_yaml(a), to_yaml(b));
  CHECK(d.key == "ppo.lr");
  CHECK(d.a == "0.0003");
  CHECK(d.b == "0.001");
  b = a;
  b.ppo.hidden = {32};
  d = first_difference(to_yaml(a), to_yaml(b));
  CHECK(d.key == "ppo.hidden");
  CHECK(d.a == "[64, 64]");
  CHECK(d.b == "[32]");
  b = a;
  b.name = "y";
  CHECK(first_difference(to_yaml(a), to_yaml(b)).key == "name");
  CHECK(first_difference(to_yaml(a), "seed: 1\n").b == "(absent)");
}
