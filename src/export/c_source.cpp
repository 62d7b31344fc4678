// C99 source of an actor snapshot (c_source.h). The generated forward follows
// ActorSnapshot::forward_reference (nn/snapshot.cpp) line by line, in float.
#include "hyperrl/export/c_source.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/core/version.h"

namespace hyperrl::exporter {

namespace {

bool is_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

// A float as a C literal that reads back to the same float (9 significant digits).
std::string literal(float v, const std::string& what) {
  if (!std::isfinite(v)) throw Error("export --format c: " + what + " holds a non-finite value");
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
  std::string s = buf;
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s + "f";
}

std::string c_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += (static_cast<unsigned char>(c) < 0x20) ? ' ' : c;
  }
  return out + "\"";
}

// `static const float NAME[n] = {...};`, eight values a line.
void array(std::ostringstream& o, const std::string& name, const std::vector<float>& v,
           const std::string& what) {
  o << "static const float " << name << "[" << std::max<size_t>(v.size(), 1) << "] = {";
  for (size_t i = 0; i < v.size(); ++i)
    o << (i % 8 == 0 ? "\n  " : " ") << literal(v[i], what) << ",";
  if (v.empty()) o << "0.0f";
  o << "\n};\n";
}

}  // namespace

CSourcePaths export_c(const nn::ActorSnapshot& a, const ExportMetadata& meta,
                      const std::string& dir, const std::string& p,
                      const std::string& model_sha256) {
  if (!is_identifier(p))
    throw Error("export --format c: the prefix '" + p + "' is not a C identifier");
  const nn::Dims& d = a.dims;
  if (meta.obs_names.size() != static_cast<size_t>(d.obs) ||
      meta.obs_scales.size() != static_cast<size_t>(d.obs) ||
      meta.lam_names.size() != static_cast<size_t>(d.lam) ||
      meta.action_names.size() != static_cast<size_t>(d.act) ||
      meta.action_scales.size() != static_cast<size_t>(d.act))
    throw Error(
        "export --format c: the metadata's names and scales do not match the policy's dims");
  const bool mlp = a.kind == "mlp", film = a.kind == "film", lora = a.kind == "lora";
  if (!mlp && !film && !lora) throw Error("export --format c: unknown actor kind '" + a.kind + "'");
  const int hidden = static_cast<int>(a.main.size()) - 1;
  const int cond = mlp ? 0 : a.head.out();
  int maxw = d.obs + (mlp ? d.lam : 0), trunkw = 1;
  for (const nn::Dense& l : a.main) maxw = std::max(maxw, l.out());
  for (const nn::Dense& t : a.trunk) trunkw = std::max(trunkw, t.out());
  std::string source = meta.source;  // into comments: no "*/" may close them early
  for (size_t at; (at = source.find("*/")) != std::string::npos;) source.replace(at, 2, "* /");
  std::string P = p;
  std::transform(P.begin(), P.end(), P.begin(), [](char c) { return std::toupper(c); });

  // ---- header ----
  std::ostringstream h;
  h << "/* " << p << ".h: the " << a.architecture << " actor of hyperrl " << HYPERRL_VERSION
    << " as C99 (docs/deployment.md). Generated: do not edit.\n"
    << " * Source: " << source << "\n"
    << " * Its SHA-256: " << model_sha256 << "\n"
    << " *\n"
    << " * action = actor(obs, lam): obs[i] = clip(raw_i / " << p << "_obs_scales[i], -1, 1),\n"
    << " * the command is delta_ref + clip(action, -1, 1) * " << p << "_action_scales (SI units).\n"
    << " * Observation (index, name, scale):\n";
  for (int i = 0; i < d.obs; ++i)
    h << " *   " << i << "  " << meta.obs_names[i] << "  " << meta.obs_scales[i] << "\n";
  h << " * Failure vector lam:";
  for (int i = 0; i < d.lam; ++i) h << " " << meta.lam_names[i];
  h << "\n * Action (name, scale):";
  for (int i = 0; i < d.act; ++i) h << " " << meta.action_names[i] << " " << meta.action_scales[i];
  h << "\n */\n#ifndef " << P << "_H\n#define " << P
    << "_H\n\n#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n"
    << "#define " << P << "_OBS_DIM " << d.obs << "\n#define " << P << "_LAM_DIM " << d.lam
    << "\n#define " << P << "_ACT_DIM " << d.act << "\n#define " << P << "_COND_DIM "
    << std::max(cond, 1) << "\n#define " << P << "_MODEL_SHA256 \"" << model_sha256
    << "\"\n#define " << P << "_ARCHITECTURE \"" << a.architecture << "\"\n\n"
    << "extern const float " << p << "_obs_scales[" << d.obs << "];\nextern const float " << p
    << "_action_scales[" << d.act << "];\nextern const char* const " << p << "_obs_names[" << d.obs
    << "];\nextern const char* const " << p << "_action_names[" << d.act << "];\n\n"
    << "/* The action for one observation and failure vector. Returns 0; -1 when an input is not\n"
    << " * finite and -2 when the output is not, with action[] set to 0 (the reference command)\n"
    << " * in both cases. Reentrant: no globals are written, nothing is allocated. */\n"
    << "int " << p << "_act(const float obs[" << d.obs << "], const float lam["
    << std::max(d.lam, 1) << "], float action[" << d.act << "]);\n\n"
    << "/* The same, keeping the hypernetwork's output for the last lam in *cache (one cache per\n"
    << " * caller; zero it before the first call). Identical results. */\n"
    << "typedef struct {\n  int valid;\n  float lam[" << std::max(d.lam, 1) << "];\n  float cond["
    << P << "_COND_DIM];\n} " << p << "_cache;\n"
    << "int " << p << "_act_cached(" << p << "_cache* cache, const float obs[" << d.obs
    << "], const float lam[" << std::max(d.lam, 1) << "], float action[" << d.act << "]);\n\n"
    << "#ifdef __cplusplus\n}\n#endif\n\n#endif\n";

  // ---- source ----
  std::ostringstream c;
  c << "/* " << p << ".c: generated by hyperrl " << HYPERRL_VERSION << " from " << source
    << " (SHA-256 " << model_sha256 << "). Do not edit. */\n#include \"" << p
    << ".h\"\n\n#include <math.h>\n\n";
  c << "const float " << p << "_obs_scales[" << d.obs << "] = {";
  for (int i = 0; i < d.obs; ++i)
    c << (i ? ", " : "") << literal(static_cast<float>(meta.obs_scales[i]), "obs_scales");
  c << "};\nconst float " << p << "_action_scales[" << d.act << "] = {";
  for (int i = 0; i < d.act; ++i)
    c << (i ? ", " : "") << literal(static_cast<float>(meta.action_scales[i]), "action_scales");
  c << "};\nconst char* const " << p << "_obs_names[" << d.obs << "] = {";
  for (int i = 0; i < d.obs; ++i) c << (i ? ", " : "") << c_string(meta.obs_names[i]);
  c << "};\nconst char* const " << p << "_action_names[" << d.act << "] = {";
  for (int i = 0; i < d.act; ++i) c << (i ? ", " : "") << c_string(meta.action_names[i]);
  c << "};\n\n";
  const auto dense_arrays = [&](const std::string& name, const nn::Dense& l) {
    array(c, p + "_" + name + "_w", l.w.data, name);
    array(c, p + "_" + name + "_b", l.b, name);
  };
  for (int l = 0; l <= hidden; ++l) dense_arrays("main" + std::to_string(l), a.main[l]);
  for (size_t t = 0; t < a.trunk.size(); ++t) dense_arrays("trunk" + std::to_string(t), a.trunk[t]);
  if (!mlp) dense_arrays("head", a.head);
  for (size_t l = 0; lora && l < a.lora_u.size(); ++l) {
    array(c, p + "_lora_u" + std::to_string(l), a.lora_u[l].data, "lora_u");
    array(c, p + "_lora_v" + std::to_string(l), a.lora_v[l].data, "lora_v");
  }
  c << "\n/* y[out] = W[out][in] x + b */\nstatic void " << p
    << "_dense(const float* w, const float* b, int out, int in, const float* x, float* y) {\n"
    << "  int o, i;\n  for (o = 0; o < out; ++o) {\n    float s = b[o];\n"
    << "    for (i = 0; i < in; ++i) s += w[o * in + i] * x[i];\n    y[o] = s;\n  }\n}\n\n"
    << "static int " << p << "_finite(const float* x, int n) {\n  int i;\n"
    << "  for (i = 0; i < n; ++i)\n    if (!isfinite(x[i])) return 0;\n  return 1;\n}\n\n";
  // conditioning c(lam) = head(tanh(T_1 tanh(T_0 lam + c_0) + c_1))
  c << "static void " << p << "_condition(const float* lam, float* cond) {\n";
  if (mlp) {
    c << "  (void)lam;\n  cond[0] = 0.0f;\n";
  } else {
    c << "  float a[" << trunkw << "], b[" << trunkw << "];\n  int i;\n  const float* x = lam;\n";
    for (size_t t = 0; t < a.trunk.size(); ++t) {
      const std::string y = t % 2 == 0 ? "a" : "b", n = p + "_trunk" + std::to_string(t);
      c << "  " << p << "_dense(" << n << "_w, " << n << "_b, " << a.trunk[t].out() << ", "
        << a.trunk[t].in() << ", x, " << y << ");\n  for (i = 0; i < " << a.trunk[t].out()
        << "; ++i) " << y << "[i] = tanhf(" << y << "[i]);\n  x = " << y << ";\n";
    }
    c << "  " << p << "_dense(" << p << "_head_w, " << p << "_head_b, " << cond << ", "
      << a.head.in() << ", x, cond);\n";
  }
  c << "}\n\n";
  // the main network
  c << "static void " << p
    << "_main(const float* obs, const float* lam, const float* cond, float* action) {\n"
    << "  float h[" << maxw << "], z[" << maxw << "];\n  int i;\n";
  if (lora) c << "  float t[" << a.rank << "];\n  int k;\n";
  c << "  for (i = 0; i < " << d.obs << "; ++i) h[i] = obs[i];\n";
  if (mlp && d.lam > 0)
    c << "  for (i = 0; i < " << d.lam << "; ++i) h[" << d.obs << " + i] = lam[i];\n";
  else
    c << "  (void)lam;\n";
  if (mlp) c << "  (void)cond;\n";
  int offset = 0;
  for (int l = 0; l < hidden; ++l) {
    const nn::Dense& L = a.main[l];
    const std::string n = p + "_main" + std::to_string(l);
    const int out = L.out(), in = L.in();
    c << "  /* hidden layer " << l << " */\n  " << p << "_dense(" << n << "_w, " << n << "_b, "
      << out << ", " << in << ", h, z);\n";
    if (film) {
      c << "  for (i = 0; i < " << out << "; ++i)\n    z[i] = (1.0f + 0.1f * cond[" << offset
        << " + i]) * z[i] + 0.1f * cond[" << offset + out << " + i];\n";
      offset += 2 * out;
    } else if (lora) {
      const std::string u = p + "_lora_u" + std::to_string(l),
                        v = p + "_lora_v" + std::to_string(l);
      c << "  for (k = 0; k < " << a.rank << "; ++k) {\n    float s = 0.0f;\n    for (i = 0; i < "
        << in << "; ++i) s += " << v << "[i * " << a.rank << " + k] * h[i];\n    t[k] = s * (cond["
        << offset << " + k] / " << a.rank << ".0f);\n  }\n  for (i = 0; i < " << out
        << "; ++i) {\n    float s = z[i];\n    for (k = 0; k < " << a.rank << "; ++k) s += " << u
        << "[i * " << a.rank << " + k] * t[k];\n    z[i] = s;\n  }\n";
      offset += a.rank;
    }
    c << "  for (i = 0; i < " << out << "; ++i) h[i] = tanhf(z[i]);\n";
  }
  const std::string n = p + "_main" + std::to_string(hidden);
  c << "  /* action head */\n  " << p << "_dense(" << n << "_w, " << n << "_b, " << d.act << ", "
    << a.main[hidden].in() << ", h, action);\n";
  if (a.squash == "tanh")
    c << "  for (i = 0; i < " << d.act << "; ++i) action[i] = tanhf(action[i]);\n";
  c << "}\n\n";
  const std::string lam_n = std::to_string(std::max(d.lam, 1));
  const auto guard = [&](const std::string& body) {
    std::ostringstream g;
    g << "  int i;\n  if (!" << p << "_finite(obs, " << d.obs << ") || !" << p << "_finite(lam, "
      << d.lam << ")) {\n    for (i = 0; i < " << d.act
      << "; ++i) action[i] = 0.0f;\n    return -1;\n  }\n"
      << body << "  if (!" << p << "_finite(action, " << d.act << ")) {\n    for (i = 0; i < "
      << d.act << "; ++i) action[i] = 0.0f;\n    return -2;\n  }\n  return 0;\n";
    return g.str();
  };
  c << "int " << p << "_act(const float obs[" << d.obs << "], const float lam[" << lam_n
    << "], float action[" << d.act << "]) {\n  float cond[" << P << "_COND_DIM];\n"
    << guard("  " + p + "_condition(lam, cond);\n  " + p + "_main(obs, lam, cond, action);\n")
    << "}\n\n";
  c << "int " << p << "_act_cached(" << p << "_cache* cache, const float obs[" << d.obs
    << "], const float lam[" << lam_n << "], float action[" << d.act << "]) {\n"
    << guard("  {\n    int same = cache->valid, j;\n    for (j = 0; j < " + std::to_string(d.lam) +
             "; ++j) same = same && cache->lam[j] == lam[j];\n    if (!same) {\n      " + p +
             "_condition(lam, cache->cond);\n      for (j = 0; j < " + std::to_string(d.lam) +
             "; ++j) cache->lam[j] = lam[j];\n      cache->valid = 1;\n    }\n  }\n  " + p +
             "_main(obs, lam, cache->cond, action);\n")
    << "}\n";

  std::filesystem::create_directories(dir);
  CSourcePaths out{(std::filesystem::path(dir) / (p + ".h")).string(),
                   (std::filesystem::path(dir) / (p + ".c")).string()};
  write_file_atomic(out.header, h.str());
  write_file_atomic(out.source, c.str());
  return out;
}

}  // namespace hyperrl::exporter
