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

// One field of an episode record: int64, double and bool (as int64) in their bytes, a string as
// its length and bytes; its type tag says which.
void put_field(std::string& s, int64_t v) { put(s, v); }
void put_field(std::string& s, double v) { put(s, v); }
void put_field(std::string& s, bool v) { put(s, static_cast<int64_t>(v)); }
void put_field(std::string& s, const std::string& v) { put_str(s, v); }
void get_field(Reader& r, int64_t& v) { v = r.get<int64_t>(); }
void get_field(Reader& r, double& v) { v = r.get<double>(); }
void get_field(Reader& r, bool& v) { v = r.get<int64_t>() != 0; }
void get_field(Reader& r, std::string& v) { v = r.get_str(); }
char tag_of(int64_t) { return 'i'; }
char tag_of(double) { return 'd'; }
char tag_of(bool) { return 'b'; }
char tag_of(const std::string&) { return 's'; }
void skip_field(Reader& r, char tag) {
  if (tag == 's')
    r.get_str();
  else
    r.get<int64_t>();
}

// The records start with the names and types of their fields, so that a checkpoint keeps reading
// after fields are added to the summary (they read as their defaults) or dropped from it (skipped).
// A record of before that header (commit 32ac2e0 and earlier) holds the first kUnnamedFields fields
// in order: new fields go at the end of the summary's lists.
constexpr uint64_t kNamedRecords = 0xfffffffffffffffeull;  // never an episode count
constexpr int kUnnamedFields = 30;

}  // namespace

std::string encode_episodes(const std::deque<env::EpisodeInfo>& episodes) {
  std::string s;
  put(s, kNamedRecords);
  const env::EpisodeInfo layout;
  uint64_t fields = 0;
  env::each_episode_field(layout, [&](const char*, const auto&) { ++fields; });
  put(s, fields);
  env::each_episode_field(layout, [&](const char* name, const auto& v) {
    put_str(s, name);
    s += tag_of(v);
  });
  put(s, static_cast<uint64_t>(episodes.size()));
  for (const env::EpisodeInfo& e : episodes)
    env::each_episode_field(e, [&](const char*, const auto& v) { put_field(s, v); });
  return s;
}

std::deque<env::EpisodeInfo> decode_episodes(const std::string& bytes, const std::string& what) {
  Reader r{bytes, what};
  std::deque<env::EpisodeInfo> out;
  uint64_t n = r.get<uint64_t>();
  // the stored fields' names and tags (unnamed records: the first kUnnamedFields of today's)
  std::vector<std::pair<std::string, char>> stored;
  if (n == kNamedRecords) {
    const auto k = r.get<uint64_t>();
    if (k > 4096)
      throw CheckpointError(what + ": the episode record names " + std::to_string(k) + " fields");
    for (uint64_t j = 0; j < k; ++j) {
      std::string name = r.get_str();
      r.need(1);
      stored.emplace_back(std::move(name), r.s[r.pos++]);
    }
    n = r.get<uint64_t>();
  } else {
    const env::EpisodeInfo layout;
    env::each_episode_field(layout, [&](const char* name, const auto& v) {
      if (static_cast<int>(stored.size()) < kUnnamedFields) stored.emplace_back(name, tag_of(v));
    });
  }
  for (uint64_t j = 0; j < n; ++j) {
    env::EpisodeInfo e;
    for (const auto& field_of_record : stored) {
      const std::string& name = field_of_record.first;  // not a structured binding: lambdas
      const char tag = field_of_record.second;          // capture them only from C++20 on
      bool known = false;
      env::each_episode_field(e, [&](const char* field, auto& v) {
        if (known || name != field) return;
        if (tag != tag_of(v))
          throw CheckpointError(what + ": the episode record's field '" + name +
                                "' has another type than this version's");
        get_field(r, v);
        known = true;
      });
      if (!known) skip_field(r, tag);  // a field this version no longer has
    }
    out.push_back(std::move(e));
  }
  if (r.pos != bytes.size()) throw CheckpointError(what + ": trailing bytes in the episode record");
  return out;
}

namespace {

// A rank's own parts, decoded: env state, sampling streams [n, 4], obs0 [n, od], lam0 [n, ld].
struct RankParts {
  std::string env_state;
  torch::Tensor row_rng, obs0, lam0;
};

RankParts decode_rank_state(const std::string& bytes, const RunParts& run,
                            const std::string& what) {
  Reader r{bytes, what};
  RankParts p;
  p.env_state = r.get_str();
  const int64_t n = run.rollout.N, od = run.rollout.od, ld = run.rollout.ld;
  const auto take = [&](torch::Tensor t) {
    const auto k = static_cast<size_t>(t.numel() * t.element_size());
    r.need(k);
    std::memcpy(t.data_ptr(), bytes.data() + r.pos, k);
    r.pos += k;
    return t;
  };
  p.row_rng = take(torch::empty({n, 4}, torch::kInt64));
  p.obs0 = take(torch::empty({n, od}, torch::kFloat32));
  if (ld > 0) p.lam0 = take(torch::empty({n, ld}, torch::kFloat32));
  if (r.pos != bytes.size()) throw CheckpointError(what + ": trailing bytes in a rank's state");
  return p;
}

std::string env_state_key(int rank) {
  return rank == 0 ? "env_state" : "env_state_" + std::to_string(rank);
}

}  // namespace

std::string rank_state(const TrainState& s, const RunParts& run) {
  std::string b;
  put_str(b, run.env.save_state());
  for (const Rng& g : s.row_rng)
    b.append(reinterpret_cast<const char*>(g.state()), 4 * sizeof(uint64_t));
  const auto raw = [&](const torch::Tensor& t) {
    const torch::Tensor c = t.contiguous();
    b.append(static_cast<const char*>(c.data_ptr()),
             static_cast<size_t>(c.numel() * c.element_size()));
  };
  raw(run.rollout.obs[0]);
  if (run.rollout.ld > 0) raw(run.rollout.lam[0]);
  return b;
}

std::string checkpoint_bytes(const std::string& config_yaml, const TrainState& s,
                             const RunParts& run, const std::vector<std::string>& ranks) {
  if (ranks.empty()) throw Error("checkpoint_bytes: no rank state");
  std::vector<RankParts> parts;
  for (size_t r = 0; r < ranks.size(); ++r)
    parts.push_back(decode_rank_state(ranks[r], run, "rank " + std::to_string(r) + "'s state"));
  const auto rows = [&](torch::Tensor RankParts::*field) {
    std::vector<torch::Tensor> v;
    for (const RankParts& p : parts) v.push_back(p.*field);
    return torch::cat(v);
  };
  torch::serialize::OutputArchive ar;
  ar.write("format", c10::IValue(std::string(kCheckpointFormat)));
  ar.write("config", c10::IValue(config_yaml));
  const std::vector<char> w = nn::serialize_weights(run.model);
  ar.write("weights", bytes_tensor(std::string(w.begin(), w.end())));
  ar.write("optimizer", bytes_tensor(run.learner.save_optimizer()));
  for (size_t r = 0; r < parts.size(); ++r)
    ar.write(env_state_key(static_cast<int>(r)), bytes_tensor(parts[r].env_state));
  if (parts.size() > 1)
    ar.write("world_size", torch::tensor({static_cast<int64_t>(parts.size())}, torch::kInt64));
  // Every random stream: action noise per row, minibatch shuffling, torch's global generator.
  ar.write("row_rng", rows(&RankParts::row_rng));
  auto sr = torch::empty({4}, torch::kInt64);
  std::memcpy(sr.data_ptr<int64_t>(), s.shuffle_rng.state(), 4 * sizeof(uint64_t));
  ar.write("shuffle_rng", sr);
  ar.write("torch_rng", at::detail::getDefaultCPUGenerator().get_state());
  ar.write("counters",
           torch::tensor({s.num_timesteps, s.iteration, s.episodes.total, run.learner.n_updates()},
                         torch::kInt64));
  ar.write("best_eval", torch::tensor({s.best_eval}, torch::kFloat64));
  // The next rollout's first observation, and the recent training episodes.
  ar.write("obs0", rows(&RankParts::obs0));
  if (run.rollout.ld > 0) ar.write("lam0", rows(&RankParts::lam0));
  ar.write("episodes", bytes_tensor(encode_episodes(s.episodes.last)));
  std::ostringstream os;
  ar.save_to(os);
  return seal_archive(os.str());
}

void load_checkpoint(const std::string& bytes, const std::string& what, TrainState* s,
                     const RunParts& run, int rank, int world_size) {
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
    // The world that wrote it: one process writes no world_size entry.
    int64_t written_by = 1;
    {
      torch::Tensor ws;
      if (ar.try_read("world_size", ws)) {
        if (ws.scalar_type() != torch::kInt64 || ws.numel() != 1)
          throw CheckpointError(what + ": entry 'world_size' is malformed");
        written_by = ws.data_ptr<int64_t>()[0];
      }
    }
    if (written_by != world_size)
      throw CheckpointError(what + ": written by a world of " + std::to_string(written_by) +
                            " rank(s), this run has " + std::to_string(world_size) +
                            ": resume with the same world size");
    run.env.load_state(tensor_bytes(get(env_state_key(rank).c_str())));
    // The row-wise parts hold the world's rows; this rank's are [base, base + N).
    const int64_t N = static_cast<int64_t>(s->row_rng.size()), base = rank * N;
    t = get("row_rng", torch::kInt64);
    if (t.dim() != 2 || t.size(0) != N * world_size || t.size(1) != 4)
      throw CheckpointError(what + ": holds " + std::to_string(t.size(0)) +
                            " sampling streams, this run has " + std::to_string(N * world_size) +
                            " envs");
    for (int64_t i = 0; i < N; ++i)
      s->row_rng[i].set_state(
          reinterpret_cast<const uint64_t*>(t.data_ptr<int64_t>() + 4 * (base + i)));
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
    if (t.dim() != 2 || t.size(0) != N * world_size || t.size(1) != run.rollout.od)
      throw CheckpointError(what + ": observation buffer shape does not match this run");
    run.rollout.obs[0].copy_(t.narrow(0, base, N));
    if (run.rollout.ld > 0) {
      t = get("lam0", torch::kFloat32);
      if (t.dim() != 2 || t.size(0) != N * world_size || t.size(1) != run.rollout.ld)
        throw CheckpointError(what + ": failure-vector buffer shape does not match this run");
      run.rollout.lam[0].copy_(t.narrow(0, base, N));
    }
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

namespace {

// read(archive) on the checkpoint file `path`; a file that is not one, or is damaged, is a
// CheckpointError naming it.
template <class F>
auto read_checkpoint_entry(const std::string& path, F&& read) {
  const std::string bytes = read_file(path, kMaxCheckpointBytes);
  try {
    torch::serialize::InputArchive ar;
    open_checkpoint(ar, bytes, path);
    return read(ar);
  } catch (const c10::Error& e) {
    throw CheckpointError(path + ": unreadable checkpoint (" + e.what_without_backtrace() + ")");
  } catch (const CheckpointError&) {
    throw;
  } catch (const std::exception& e) {
    const std::string msg = e.what();
    throw CheckpointError(path + ": unreadable checkpoint (" + msg.substr(0, msg.find('\n')) + ")");
  }
}

}  // namespace

std::string checkpoint_config_yaml(const std::string& path) {
  return read_checkpoint_entry(path, [](torch::serialize::InputArchive& ar) {
    c10::IValue v;
    ar.read("config", v);
    return v.toStringRef();
  });
}

std::vector<char> checkpoint_policy_weights(const std::string& path) {
  return read_checkpoint_entry(path, [&](torch::serialize::InputArchive& ar) {
    torch::Tensor t;
    ar.read("weights", t);
    if (t.scalar_type() != torch::kUInt8)
      throw CheckpointError(path + ": the checkpoint's weights entry is not bytes");
    const std::string w = tensor_bytes(t);
    return std::vector<char>(w.begin(), w.end());
  });
}

bool is_checkpoint_file(const std::string& path) {
  try {
    (void)checkpoint_config_yaml(path);
    return true;
  } catch (const CheckpointError&) {
    return false;
  }
}

}  // namespace hyperrl::rl
