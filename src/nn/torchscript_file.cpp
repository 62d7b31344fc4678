// TorchScript files: checked bytes, then torch::jit::load from memory.
#include "hyperrl/nn/torchscript_file.h"

#include <istream>
#include <streambuf>

#include "hyperrl/core/archive.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"

namespace hyperrl::nn {
namespace {

// A read-only, seekable stream over bytes already in memory (an istringstream would copy them).
class ViewBuf final : public std::streambuf {
 public:
  explicit ViewBuf(const std::string& s) {
    char* p = const_cast<char*>(s.data());  // never written: no put area, no putback
    setg(p, p, p + s.size());
  }

 protected:
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
    const off_type base = dir == std::ios_base::beg   ? 0
                          : dir == std::ios_base::cur ? gptr() - eback()
                                                      : egptr() - eback();
    const off_type to = base + off;
    if (to < 0 || to > egptr() - eback()) return pos_type(off_type(-1));
    setg(eback(), eback() + to, egptr());
    return pos_type(to);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
    return seekoff(off_type(pos), std::ios_base::beg, which);
  }
};

}  // namespace

torch::jit::Module load_torchscript(const std::string& path) {
  return load_torchscript_bytes(read_file(path, kMaxPolicyFileBytes),
                                "TorchScript file '" + path + "'");
}

torch::jit::Module load_torchscript_bytes(const std::string& bytes, const std::string& what) {
  verify_archive(bytes, what);
  try {
    ViewBuf buf(bytes);
    std::istream in(&buf);
    return torch::jit::load(in);
  } catch (const c10::Error& e) {
    const std::string msg = e.what_without_backtrace();
    throw CheckpointError("cannot load " + what + ": " + msg.substr(0, msg.find('\n')));
  } catch (const std::exception& e) {
    // e.g. the TorchScript compiler's error on damaged code in an unsealed (pre-seal) file, whose
    // deflated code records the layout check cannot CRC (found by fuzz_torchscript)
    const std::string msg = e.what();
    throw CheckpointError("cannot load " + what +
                          " (corrupt code record?): " + msg.substr(0, msg.find('\n')));
  }
}

}  // namespace hyperrl::nn
