// Checkpoint bytes: a torch archive of named entries, tagged with its format.
#include "hyperrl/rl/train_state.h"

#include <cstring>
#include <sstream>

#include "hyperrl/core/archive.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"
#include "hyperrl/rl/ppo.h"
#include "hyperrl/rl/trainer.h"

namespace hyperrl::rl {

namespace {

// 2: the episode window holds full records (format 1 kept 8 doubles per episode).
constexpr const char* kCheckpointFormat = "hyperrl-checkpoint-2";

torch::Tensor bytes_tensor(const std::string& s) {
  auto t = torch::empty({static_cast<int64_t>(s.size())}, torch::kUInt8);
  if (!s.empty()) std::memcpy(t.data_ptr<uint8_t>(), s.data(), s.size());
  return t;
}

std::string tensor_bytes(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  return std::string(reinterpret_cast<const char*>(c.data_ptr<uint8_t>()),
                     static_cast<size_t>(c.numel()));
}

// Loads a checkpoint archive and checks its format tag; c10::Error passes to the caller.
void open_checkpoint(torch::serialize::InputArchive& ar, const std::string& bytes,
                     const std::string& what) {
  verify_archive(bytes, what);  // before LibTorch reads a byte of it
  ar.load_from(bytes.data(), bytes.size());
  c10::IValue v;
  ar.read("format", v);
  if (!v.isString() || v.toStringRef() != kCheckpointFormat)
    throw CheckpointError(what + ": not a hyperrl checkpoint of format " + kCheckpointFormat +
                          " (format mismatch)");
}

template <class T>
void put(std::string& s, const T& v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
void put_str(std::string& s, const std::string& v) {
  put(s, static_cast<uint64_t>(v.size()));
  s += v;
}

struct Reader {
  const std::string& s;
  const std::string& what;
  size_t pos = 0;
  void need(size_t n) const {
    if (pos + n > s.size()) throw CheckpointError(what + ": the episode record is truncated");
  }
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, s.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
  std::string get_str() {
    const auto n = static_cast<size_t>(get<uint64_t>());
    need(n);
    std::string v = s.substr(pos, n);
    pos += n;
    return v;
  }
};

}  // namespace

std::string encode_episodes(const std::deque<env::EpisodeInfo>& episodes) {
  std::string s;
  put(s, static_cast<uint64_t>(episodes.size()));
  for (const env::EpisodeInfo& e : episodes) {
    put(s, e.row);
    put(s, e.index);
    put(s, e.ep_return);
    put(s, e.length);
    put(s, e.mpe);
    put(s, e.maxpe);
    put_str(s, e.cause);
    put_str(s, e.scenario);
    put_str(s, e.actuator);
    put(s, e.lam_bar);
  }
  return s;
}

std::deque<env::EpisodeInfo> decode_episodes(const std::string& bytes, const std::string& what) {
  Reader r{bytes, what};
  std::deque<env::EpisodeInfo> out;
  const auto n = r.get<uint64_t>();
  for (uint64_t j = 0; j < n; ++j) {
    env::EpisodeInfo e;
    e.row = r.get<int64_t>();
    e.index = r.get<int64_t>();
    e.ep_return = r.get<double>();
    e.length = r.get<int64_t>();
    e.mpe = r.get<double>();
    e.maxpe = r.get<double>();
    e.cause = r.get_str();
    e.scenario = r.get_str();
    e.actuator = r.get_str();
    e.lam_bar = r.get<double>();
    out.push_back(std::move(e));
  }
  if (r.pos != bytes.size()) throw CheckpointError(what + ": trailing bytes in the episode record");
  return out;
}

std::string checkpoint_bytes(const std::string& config_yaml, const TrainState& s,
                             const RunParts& run) {
  torch::serialize::OutputArchive ar;
  ar.write("format", c10::IValue(std::string(kCheckpointFormat)));
  ar.write("config", c10::IValue(config_yaml));
  const std::vector<char> w = nn::serialize_weights(run.model);
  ar.write("weights", bytes_tensor(std::string(w.begin(), w.end())));
  ar.write("optimizer", bytes_tensor(run.learner.save_optimizer()));
  ar.write("env_state", bytes_tensor(run.env.save_state()));
  // Every random stream: action noise per row, minibatch shuffling, torch's global generator.
  const int64_t N = static_cast<int64_t>(s.row_rng.size());
  auto rr = torch::empty({N, 4}, torch::kInt64);
  for (int64_t i = 0; i < N; ++i)
    std::memcpy(rr.data_ptr<int64_t>() + 4 * i, s.row_rng[i].state(), 4 * sizeof(uint64_t));
  ar.write("row_rng", rr);
  auto sr = torch::empty({4}, torch::kInt64);
  std::memcpy(sr.data_ptr<int64_t>(), s.shuffle_rng.state(), 4 * sizeof(uint64_t));
  ar.write("shuffle_rng", sr);
  ar.write("torch_rng", at::detail::getDefaultCPUGenerator().get_state());
  ar.write("counters",
           torch::tensor({s.num_timesteps, s.iteration, s.episodes.total, run.learner.n_updates()},
                         torch::kInt64));
  ar.write("best_eval", torch::tensor({s.best_eval}, torch::kFloat64));
  // The next rollout's first observation, and the recent training episodes.
  ar.write("obs0", run.rollout.obs[0].clone());
  if (run.rollout.ld > 0) ar.write("lam0", run.rollout.lam[0].clone());
  ar.write("episodes", bytes_tensor(encode_episodes(s.episodes.last)));
  std::ostringstream os;
  ar.save_to(os);
  return seal_archive(os.str());
}

void load_checkpoint(const std::string& bytes, const std::string& what, TrainState* s,
                     const RunParts& run) {
  try {
    torch::serialize::InputArchive ar;
    open_checkpoint(ar, bytes, what);
    // A fresh tensor per key: InputArchive::read into a defined tensor would set_() it in place.
    // Kind, dtype and (when given) element count of every entry, before any raw read of it.
    const auto get = [&](const char* key, torch::ScalarType dtype = torch::kUInt8,
                         int64_t numel = -1) {
      torch::Tensor x;
      ar.read(key, x);
      if (x.scalar_type() != dtype || x.layout() != torch::kStrided)
        throw CheckpointError(what + ": entry '" + key + "' has dtype " +
                              std::string(c10::toString(x.scalar_type())) + ", expected " +
                              std::string(c10::toString(dtype)));
      if (numel >= 0 && x.numel() != numel)
        throw CheckpointError(what + ": entry '" + key + "' holds " + std::to_string(x.numel()) +
                              " values, expected " + std::to_string(numel));
      return x.contiguous();
    };
    torch::Tensor t = get("weights");
    const std::string w = tensor_bytes(t);
    nn::deserialize_weights(run.model, std::vector<char>(w.begin(), w.end()), what);
    run.learner.load_optimizer(tensor_bytes(get("optimizer")));
    run.env.load_state(tensor_bytes(get("env_state")));
    const int64_t N = static_cast<int64_t>(s->row_rng.size());
    t = get("row_rng", torch::kInt64);
    if (t.dim() != 2 || t.size(0) != N || t.size(1) != 4)
      throw CheckpointError(what + ": holds " + std::to_string(t.size(0)) +
                            " sampling streams, this run has " + std::to_string(N) + " envs");
    for (int64_t i = 0; i < N; ++i)
      s->row_rng[i].set_state(reinterpret_cast<const uint64_t*>(t.data_ptr<int64_t>() + 4 * i));
    t = get("shuffle_rng", torch::kInt64, 4);
    s->shuffle_rng.set_state(reinterpret_cast<const uint64_t*>(t.data_ptr<int64_t>()));
    t = get("torch_rng");
    at::Generator gen = at::detail::getDefaultCPUGenerator();  // a handle sharing the global state
    gen.set_state(t);
    t = get("counters", torch::kInt64, 4);
    const int64_t* c = t.data_ptr<int64_t>();
    s->num_timesteps = c[0];
    s->iteration = c[1];
    s->episodes.total = c[2];
    run.learner.set_n_updates(c[3]);
    t = get("best_eval", torch::kFloat64, 1);
    s->best_eval = t.data_ptr<double>()[0];
    t = get("obs0", torch::kFloat32);
    if (t.sizes() != run.rollout.obs[0].sizes())
      throw CheckpointError(what + ": observation buffer shape does not match this run");
    run.rollout.obs[0].copy_(t);
    if (run.rollout.ld > 0) run.rollout.lam[0].copy_(get("lam0", torch::kFloat32));
    s->episodes.last = decode_episodes(tensor_bytes(get("episodes")), what);
  } catch (const c10::Error& e) {
    throw CheckpointError(what + ": unreadable or incomplete checkpoint (" +
                          e.what_without_backtrace() + ")");
  } catch (const CheckpointError&) {
    throw;
  } catch (const std::exception& e) {  // LibTorch's non-c10 errors (e.g. damaged TorchScript code)
    const std::string msg = e.what();
    throw CheckpointError(what + ": unreadable checkpoint (" + msg.substr(0, msg.find('\n')) + ")");
  }
}

std::string checkpoint_config_yaml(const std::string& path) {
  const std::string bytes = read_file(path);
  try {
    torch::serialize::InputArchive ar;
    open_checkpoint(ar, bytes, path);
    c10::IValue v;
    ar.read("config", v);
    return v.toStringRef();
  } catch (const c10::Error& e) {
    throw CheckpointError(path + ": unreadable checkpoint (" + e.what_without_backtrace() + ")");
  } catch (const CheckpointError&) {
    throw;
  } catch (const std::exception& e) {
    const std::string msg = e.what();
    throw CheckpointError(path + ": unreadable checkpoint (" + msg.substr(0, msg.find('\n')) + ")");
  }
}

}  // namespace hyperrl::rl
