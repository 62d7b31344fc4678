// TorchScript, plain-weights and JSON export of an actor snapshot. The module is assembled in C++
// with register_parameter + define(); its script uses only aten builtins (no Python-only
// constructs) and the same ops, in the same order, as nn::MainNetImpl::forward.
#include "hyperrl/export/torchscript.h"

#include <torch/script.h>
#include <torch/torch.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "hyperrl/core/archive.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/nn/actor_critic.h"

namespace hyperrl::exporter {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "hyperrl-actor-v1";

// A named tensor of the exported actor, in file order.
struct NamedMatrix {
  std::string name;
  std::vector<int64_t> shape;
  const std::vector<float>* data;
};

std::vector<NamedMatrix> actor_tensors(const nn::ActorSnapshot& a) {
  std::vector<NamedMatrix> t;
  const size_t hidden = a.main.size() - 1;
  for (size_t l = 0; l < a.main.size(); ++l) {
    const std::string n = l < hidden ? "l" + std::to_string(l) : "out";
    const nn::Dense& d = a.main[l];
    t.push_back({n + "_w", {d.out(), d.in()}, &d.w.data});
    t.push_back({n + "_b", {d.out()}, &d.b});
    if (a.kind == "lora" && l < hidden) {
      t.push_back({n + "_u", {a.lora_u[l].rows, a.lora_u[l].cols}, &a.lora_u[l].data});
      t.push_back({n + "_v", {a.lora_v[l].rows, a.lora_v[l].cols}, &a.lora_v[l].data});
    }
  }
  for (size_t l = 0; l < a.trunk.size(); ++l) {
    const nn::Dense& d = a.trunk[l];
    t.push_back({"t" + std::to_string(l) + "_w", {d.out(), d.in()}, &d.w.data});
    t.push_back({"t" + std::to_string(l) + "_b", {d.out()}, &d.b});
  }
  if (a.kind != "mlp") {
    t.push_back({"head_w", {a.head.out(), a.head.in()}, &a.head.w.data});
    t.push_back({"head_b", {a.head.out()}, &a.head.b});
  }
  return t;
}

std::vector<float> film_offset(const nn::ActorSnapshot& a) {
  std::vector<float> offset;
  for (size_t l = 0; l + 1 < a.main.size(); ++l) {
    offset.insert(offset.end(), a.main[l].out(), 1.0f);
    offset.insert(offset.end(), a.main[l].out(), 0.0f);
  }
  return offset;
}

std::string json_string(const std::string& s) {
  std::ostringstream o;
  o << '"';
  for (char c : s) {
    switch (c) {
      case '"':
        o << "\\\"";
        break;
      case '\\':
        o << "\\\\";
        break;
      case '\n':
        o << "\\n";
        break;
      case '\t':
        o << "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20)
          o << "\\u" << std::hex << std::setw(4) << std::setfill('0') << static_cast<int>(c)
            << std::dec;
        else
          o << c;
    }
  }
  o << '"';
  return o.str();
}

template <class T, class F>
std::string json_list(const std::vector<T>& v, F fmt) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + fmt(v[i]);
  return s + "]";
}

std::string num(double x) {
  std::ostringstream o;
  o << std::setprecision(17) << x;
  return o.str();
}

void check_metadata(const nn::ActorSnapshot& a, const ExportMetadata& m) {
  auto need = [](size_t got, int want, const char* what) {
    if (got != static_cast<size_t>(want))
      throw Error(std::string("export: ") + what + " has " + std::to_string(got) +
                  " entries, the actor has " + std::to_string(want));
  };
  need(m.obs_names.size(), a.dims.obs, "obs_names");
  need(m.obs_scales.size(), a.dims.obs, "obs_scales");
  need(m.lam_names.size(), a.dims.lam, "lam_names");
  need(m.action_names.size(), a.dims.act, "action_names");
  need(m.action_scales.size(), a.dims.act, "action_scales");
}

}  // namespace

ExportMetadata default_metadata(const nn::Dims& dims) {
  ExportMetadata m;
  for (int i = 0; i < dims.obs; ++i) m.obs_names.push_back("obs" + std::to_string(i));
  for (int i = 0; i < dims.lam; ++i) m.lam_names.push_back("lam" + std::to_string(i));
  for (int i = 0; i < dims.act; ++i) m.action_names.push_back("act" + std::to_string(i));
  m.obs_scales.assign(dims.obs, 1.0);
  m.action_scales.assign(dims.act, 1.0);
  return m;
}

std::string torchscript_source(const nn::ActorSnapshot& a) {
  std::ostringstream s;
  s << "def forward(self, obs: Tensor, lam: Tensor) -> Tensor:\n";
  const size_t hidden = a.main.size() - 1;
  if (a.kind == "mlp") {
    s << (a.dims.lam > 0 ? "    h = torch.cat([obs, lam], 1)\n" : "    h = obs\n");
  } else {
    s << "    m = self.modulation(lam)\n"
      << "    h = obs\n";
  }
  int64_t offset = 0;
  for (size_t l = 0; l < hidden; ++l) {
    const std::string n = "self.l" + std::to_string(l);
    const int w = a.main[l].out();
    s << "    y = torch.linear(h, " << n << "_w, " << n << "_b)\n";
    if (a.kind == "film") {
      s << "    y = torch.addcmul(m.narrow(1, " << offset + w << ", " << w << "), m.narrow(1, "
        << offset << ", " << w << "), y)\n";
      offset += 2 * w;
    } else if (a.kind == "lora") {
      s << "    y = torch.addmm(y, torch.mm(h, " << n << "_v) * m.narrow(1, " << offset << ", "
        << a.rank << "), " << n << "_u.t())\n";
      offset += a.rank;
    }
    s << "    h = torch.tanh(y)\n";
  }
  if (a.squash == "tanh")  // the squashed Gaussian acts with tanh of its mean
    s << "    return torch.tanh(torch.linear(h, self.out_w, self.out_b))\n";
  else
    s << "    return torch.linear(h, self.out_w, self.out_b)\n";
  if (a.kind == "mlp") return s.str();
  const std::string forward = s.str();
  s.str("");
  // The hypernetwork: once per distinct λ row for large batches (as the C++ module does), so both
  // perform the same floating-point operations. Defined before forward, which calls it.
  s << "def hyper(self, lam: Tensor) -> Tensor:\n"
    << "    z = torch.tanh(torch.linear(lam, self.t0_w, self.t0_b))\n"
    << "    z = torch.tanh(torch.linear(z, self.t1_w, self.t1_b))\n";
  if (a.kind == "film")
    s << "    return torch.linear(z, self.head_w, self.head_b) * 0.1 + self.film_offset\n";
  else
    s << "    return torch.linear(z, self.head_w, self.head_b) / " << a.rank << ".0\n";
  s << "\n"
    << "def modulation(self, lam: Tensor) -> Tensor:\n";
  if (a.dedup_min_batch > 0)
    s << "    if lam.size(0) >= " << a.dedup_min_batch << ":\n"
      << "        rows, inverse, counts = torch.unique_dim(lam, 0, True, True, False)\n"
      << "        if rows.size(0) <= " << nn::kMaxDistinctLambda << ":\n"
      << "            return self.hyper(rows).index_select(0, inverse)\n";
  s << "    return self.hyper(lam)\n\n";
  return s.str() + forward;
}

torch::jit::Module build_torchscript(const nn::ActorSnapshot& a, const ExportMetadata& meta) {
  check_metadata(a, meta);
  torch::jit::Module m("HyperrlActor");
  auto tensor = [](const std::vector<float>& data, const std::vector<int64_t>& shape) {
    return torch::from_blob(const_cast<float*>(data.data()), shape, torch::kFloat32).clone();
  };
  for (const NamedMatrix& t : actor_tensors(a))
    m.register_parameter(t.name, tensor(*t.data, t.shape), false);
  if (a.kind == "film") {
    const std::vector<float> off = film_offset(a);
    m.register_buffer("film_offset", tensor(off, {static_cast<int64_t>(off.size())}));
  }
  m.register_buffer("log_std", tensor(a.log_std, {static_cast<int64_t>(a.log_std.size())}));
  std::vector<int64_t> hidden;
  for (size_t l = 0; l + 1 < a.main.size(); ++l) hidden.push_back(a.main[l].out());
  auto strings = [](const std::vector<std::string>& v) { return c10::List<std::string>(v); };
  auto floats = [](const std::vector<double>& v) { return c10::List<double>(v); };
  m.register_attribute("format", c10::StringType::get(), std::string(kFormat));
  m.register_attribute("architecture", c10::StringType::get(), a.architecture);
  m.register_attribute("kind", c10::StringType::get(), a.kind);
  m.register_attribute("obs_dim", c10::IntType::get(), static_cast<int64_t>(a.dims.obs));
  m.register_attribute("lam_dim", c10::IntType::get(), static_cast<int64_t>(a.dims.lam));
  m.register_attribute("act_dim", c10::IntType::get(), static_cast<int64_t>(a.dims.act));
  m.register_attribute("hidden", c10::ListType::ofInts(), c10::List<int64_t>(hidden));
  m.register_attribute("lora_rank", c10::IntType::get(), static_cast<int64_t>(a.rank));
  m.register_attribute("action_squash", c10::StringType::get(), a.squash);
  m.register_attribute("obs_names", c10::ListType::ofStrings(), strings(meta.obs_names));
  m.register_attribute("obs_scales", c10::ListType::ofFloats(), floats(meta.obs_scales));
  m.register_attribute("lam_names", c10::ListType::ofStrings(), strings(meta.lam_names));
  m.register_attribute("action_names", c10::ListType::ofStrings(), strings(meta.action_names));
  m.register_attribute("action_scales", c10::ListType::ofFloats(), floats(meta.action_scales));
  m.register_attribute("source", c10::StringType::get(), meta.source);
  m.define(torchscript_source(a));
  m.eval();
  return m;
}

bool snapshot_of_torchscript(const torch::jit::Module& m, nn::ActorSnapshot* out) {
  try {
    if (!m.hasattr("format") || m.attr("format").toStringRef() != kFormat) return false;
    nn::ActorSnapshot a;
    a.kind = m.attr("kind").toStringRef();
    a.architecture = m.attr("architecture").toStringRef();
    a.dims = nn::Dims{static_cast<int>(m.attr("obs_dim").toInt()),
                      static_cast<int>(m.attr("lam_dim").toInt()),
                      static_cast<int>(m.attr("act_dim").toInt())};
    a.rank = static_cast<int>(m.attr("lora_rank").toInt());
    // written since the squashed Gaussian exists; a module without it acts with its mean
    a.squash = m.hasattr("action_squash") ? m.attr("action_squash").toStringRef() : "none";
    if (a.squash != "none" && a.squash != "tanh") return false;
    const auto hidden = m.attr("hidden").toIntList();
    const auto tensor = [&](const std::string& name) {
      return m.attr(name).toTensor().to(torch::kFloat32).contiguous();
    };
    // The shapes the equations need, from the module's own tensors; actor_tensors (the export's
    // names and shapes) is then the check that this is the layout build_torchscript writes.
    const auto matrix = [&](const std::string& name) {
      const torch::Tensor t = tensor(name);
      nn::Matrix x;
      x.rows = static_cast<int>(t.size(0));
      x.cols = static_cast<int>(t.dim() > 1 ? t.size(1) : 1);
      x.data.assign(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
      return x;
    };
    const auto dense = [&](const std::string& p) {
      nn::Dense d;
      d.w = matrix(p + "_w");
      d.b = matrix(p + "_b").data;
      return d;
    };
    for (size_t l = 0; l < hidden.size(); ++l) {
      const std::string n = "l" + std::to_string(l);
      a.main.push_back(dense(n));
      if (a.kind == "lora") {
        a.lora_u.push_back(matrix(n + "_u"));
        a.lora_v.push_back(matrix(n + "_v"));
      }
    }
    a.main.push_back(dense("out"));
    if (a.kind != "mlp") {
      a.trunk = {dense("t0"), dense("t1")};
      a.head = dense("head");
    }
    const torch::Tensor ls = tensor("log_std");
    a.log_std.assign(ls.data_ptr<float>(), ls.data_ptr<float>() + ls.numel());
    for (const NamedMatrix& t : actor_tensors(a)) {
      const torch::Tensor x = tensor(t.name);
      if (x.sizes().vec() != t.shape) return false;
    }
    *out = std::move(a);
    return true;
  } catch (const c10::Error&) {
    return false;  // an attribute missing or of another type: not our module
  }
}

ExportPaths export_snapshot(const nn::ActorSnapshot& a, const ExportMetadata& meta,
                            const std::string& out_path) {
  ExportPaths p;
  const fs::path out(out_path);
  p.module = out.string();
  fs::path stem = out;
  stem.replace_extension();
  p.weights = stem.string() + ".weights.bin";
  p.json = stem.string() + ".json";
  std::error_code ec;
  if (out.has_parent_path()) fs::create_directories(out.parent_path(), ec);

  // A diverged policy is refused before anything is written (a NaN actor must never be deployed).
  for (const NamedMatrix& t : actor_tensors(a))
    for (float v : *t.data)
      if (!std::isfinite(v))
        throw Error("export: the policy's " + t.name +
                    " holds non-finite values (a diverged training); nothing was written");
  for (float v : a.log_std)
    if (!std::isfinite(v))
      throw Error(
          "export: the policy's log_std is non-finite (a diverged training); nothing was "
          "written");

  // TorchScript archive, serialised in memory and written atomically like every artefact.
  torch::jit::Module m = build_torchscript(a, meta);
  std::ostringstream archive;
  try {
    m.save(archive);
  } catch (const c10::Error& e) {
    throw Error("export: cannot serialise '" + p.module +
                "': " + std::string(e.what_without_backtrace()));
  }
  write_file_atomic(p.module, seal_archive(archive.str()));

  // Plain weights: float32 little-endian, tensors concatenated in table order.
  std::vector<NamedMatrix> tensors = actor_tensors(a);
  const std::vector<float> off = film_offset(a);
  if (a.kind == "film")
    tensors.push_back({"film_offset", {static_cast<int64_t>(off.size())}, &off});
  tensors.push_back({"log_std", {static_cast<int64_t>(a.log_std.size())}, &a.log_std});
  std::string bin, table;
  size_t offset = 0;
  for (size_t i = 0; i < tensors.size(); ++i) {
    const auto& t = tensors[i];
    for (float f : *t.data) {  // explicit little-endian bytes
      uint32_t u;
      std::memcpy(&u, &f, 4);
      const char b[4] = {static_cast<char>(u & 0xff), static_cast<char>((u >> 8) & 0xff),
                         static_cast<char>((u >> 16) & 0xff), static_cast<char>((u >> 24) & 0xff)};
      bin.append(b, 4);
    }
    table += std::string(i ? ",\n" : "") + "    {\"name\": " + json_string(t.name) +
             ", \"shape\": " + json_list(t.shape, [](int64_t v) { return std::to_string(v); }) +
             ", \"offset_bytes\": " + std::to_string(offset) + "}";
    offset += t.data->size() * 4;
  }
  write_file_atomic(p.weights, bin);

  // JSON description.
  std::vector<int> hidden;
  for (size_t l = 0; l + 1 < a.main.size(); ++l) hidden.push_back(a.main[l].out());
  auto str = [](const std::string& s) { return json_string(s); };
  auto dbl = [](double x) { return num(x); };
  std::ostringstream js;
  js << "{\n"
     << "  \"format\": " << json_string(kFormat) << ",\n"
     << "  \"architecture\": " << json_string(a.architecture) << ",\n"
     << "  \"kind\": " << json_string(a.kind) << ",\n"
     << "  \"dims\": {\"obs\": " << a.dims.obs << ", \"lam\": " << a.dims.lam
     << ", \"act\": " << a.dims.act << "},\n"
     << "  \"hidden\": " << json_list(hidden, [](int v) { return std::to_string(v); }) << ",\n"
     << "  \"lora_rank\": " << a.rank << ",\n"
     << "  \"action_squash\": " << json_string(a.squash)
     << ",  \"action\": " << json_string(a.squash == "tanh" ? "tanh(mean)" : "mean") << ",\n"
     << "  \"activation\": \"tanh\",\n"
     << "  \"equations\": "
     << json_string(a.kind == "mlp"
                        ? "h0 = [obs, lam]; h_{l+1} = tanh(W_l h_l + b_l); mean = W_out h_L + b_out"
                    : a.kind == "film" ? "z = tanh(t1_w tanh(t0_w lam + t0_b) + t1_b); m = 0.1 "
                                         "(head_w z + head_b) + film_offset = "
                                         "[s_0, t_0, s_1, t_1, ...]; h0 = obs; h_{l+1} = tanh(s_l "
                                         "* (W_l h_l + b_l) + t_l); "
                                         "mean = W_out h_L + b_out"
                                       : "z = tanh(t1_w tanh(t0_w lam + t0_b) + t1_b); r = (head_w "
                                         "z + head_b) / lora_rank = "
                                         "[r_0, r_1, ...]; h0 = obs; h_{l+1} = tanh(W_l h_l + b_l "
                                         "+ U_l ((V_l^T h_l) * r_l)); "
                                         "mean = W_out h_L + b_out")
     << ",\n"
     << "  \"torchscript\": " << json_string(torchscript_source(a)) << ",\n"
     << "  \"module_file\": " << json_string(fs::path(p.module).filename().string()) << ",\n"
     << "  \"weights_file\": " << json_string(fs::path(p.weights).filename().string()) << ",\n"
     << "  \"dtype\": \"float32\",\n  \"byte_order\": \"little\",\n"
     << "  \"tensors\": [\n"
     << table << "\n  ],\n"
     << "  \"observation\": {\"names\": " << json_list(meta.obs_names, str) << ",\n"
     << "                  \"scales\": " << json_list(meta.obs_scales, dbl) << "},\n"
     << "  \"failure_vector\": {\"names\": " << json_list(meta.lam_names, str) << "},\n"
     << "  \"action\": {\"names\": " << json_list(meta.action_names, str) << ",\n"
     << "             \"scales\": " << json_list(meta.action_scales, dbl) << "},\n"
     << "  \"source\": " << json_string(meta.source) << "\n"
     << "}\n";
  write_file_atomic(p.json, js.str());
  return p;
}

ExportPaths export_policy(nn::ActorCriticImpl& model, const ExportMetadata& meta,
                          const std::string& out_path) {
  return export_snapshot(model.actor_snapshot(), meta, out_path);
}

}  // namespace hyperrl::exporter
