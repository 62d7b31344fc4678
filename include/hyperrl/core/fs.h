// Crash-safe artefact files: every file hyperrl writes (weights, checkpoints, exports, evaluation
// tables, traces) goes to a temporary file in the same folder, is synced, then renamed over the
// target and the folder synced, so a reader sees the old or the new content, never a torn or an
// empty file (POSIX rename(2)).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace hyperrl {

/// Writes `bytes` to `path` atomically: a temporary file path + ".tmp.<pid>.<n>" (unique, so two
/// writers never share one), every byte written, fsync, close (each
/// checked), rename over `path`, fsync of the folder. Throws hyperrl::CheckpointError on any I/O
/// failure (the temporary file is removed), so success always means the whole content is on disk.
void write_file_atomic(const std::string& path, std::string_view bytes);

/// Appends `bytes` to `path` (created if missing) in one write(2) (O_APPEND). On any failure (a
/// full disk included) the file is cut back to its previous length, so no torn line is left, and
/// hyperrl::CheckpointError is thrown. Not synced: the rows it appends are replayed from the last
/// checkpoint on --resume.
void append_file(const std::string& path, std::string_view bytes);

/// An exclusive advisory lock (flock(2)) on `folder`/.lock, held until destruction or process exit
/// (the kernel drops it even on kill -9). The folder is created if needed. A second holder, in this
/// or another process, gets hyperrl::Error naming the folder and the holder's pid.
class FolderLock {
 public:
  explicit FolderLock(const std::string& folder);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

/// An output folder written as one set (docs/hardening.md, "Outputs as a set"): the constructor
/// takes the lock `.NAME.lock` beside `dir` (a second writer of the same folder gets
/// hyperrl::Error naming `command`) and makes an empty staging folder `.NAME.staging.<pid>`;
/// everything is written into staging(); commit() swaps it in whole, the previous set removed.
/// Destroyed without commit() (a failure, an exception), it removes the staging folder and leaves
/// the previous set as it was, so no output mixes two runs and nothing of an older set survives.
class OutputSet {
 public:
  OutputSet(const std::string& dir, const std::string& command);
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& dir() const { return final_; }
  void commit();

 private:
  std::filesystem::path final_, parent_, staging_;
  std::string base_;
  std::unique_ptr<FolderLock> lock_;
};

/// The largest policy file (weights or TorchScript) hyperrl reads: 256 MiB, 64 M float parameters,
/// where the paper's networks have 30 k. A larger file is refused before a byte of it is read.
constexpr uint64_t kMaxPolicyFileBytes = uint64_t{256} << 20;
/// The largest checkpoint hyperrl reads: 16 GiB (a checkpoint holds every env row's state, about
/// 7 kB a row: 2.3 M rows).
constexpr uint64_t kMaxCheckpointBytes = uint64_t{16} << 30;

/// Reads a whole file into one buffer (no second copy). Throws hyperrl::CheckpointError when it is
/// missing, cannot be read, or is larger than `max_bytes` (checked before reading).
std::string read_file(const std::string& path, uint64_t max_bytes = UINT64_MAX);
/// The same into a std::vector<char> (what LibTorch's pickle reader takes), without a copy.
std::vector<char> read_file_bytes(const std::string& path, uint64_t max_bytes = UINT64_MAX);

/// Test seam of write_file_atomic: when set, it is called with the target path after the first
/// half of the bytes is in the temporary file and before the rest is written (a crash test makes
/// the process die there). Null, the default, outside tests. Not thread-safe: set it before
/// writing starts.
using WriteHook = void (*)(const std::string& path);
void set_write_hook_for_testing(WriteHook hook);

}  // namespace hyperrl
