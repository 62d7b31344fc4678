// Atomic file replacement (temporary file + fsync + rename + folder fsync) and whole-file reads.
#include "hyperrl/core/fs.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "hyperrl/core/error.h"

namespace hyperrl {

namespace {

WriteHook g_write_hook = nullptr;

std::string errno_text() { return std::strerror(errno); }

void write_all(int fd, const char* p, size_t n, const std::string& path) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      throw CheckpointError("cannot write " + path + ": " + errno_text());
    }
    p += w;
    n -= static_cast<size_t>(w);
  }
}

std::string dir_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
}

}  // namespace

void set_write_hook_for_testing(WriteHook hook) { g_write_hook = hook; }

void write_file_atomic(const std::string& path, std::string_view bytes) {
  static std::atomic<uint64_t> serial{0};
  const std::string tmp =
      path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(serial++);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw CheckpointError("cannot create " + tmp + ": " + errno_text());
  try {
    // In two halves, so a test hook can stop the process with the file half written.
    const size_t half = bytes.size() / 2;
    write_all(fd, bytes.data(), half, tmp);
    if (g_write_hook) g_write_hook(path);
    write_all(fd, bytes.data() + half, bytes.size() - half, tmp);
    if (::fsync(fd) != 0) throw CheckpointError("cannot sync " + tmp + ": " + errno_text());
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    const std::string why = errno_text();
    ::unlink(tmp.c_str());
    throw CheckpointError("cannot close " + tmp + ": " + why);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = errno_text();
    ::unlink(tmp.c_str());
    throw CheckpointError("cannot rename " + tmp + " to " + path + ": " + why);
  }
  // Make the rename itself durable.
  const int dfd = ::open(dir_of(path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) throw CheckpointError("cannot open the folder of " + path + ": " + errno_text());
  // EINVAL: the file system cannot sync folders (the rename is then as durable as it gets).
  const bool failed = ::fsync(dfd) != 0 && errno != EINVAL;
  const std::string why = failed ? errno_text() : "";
  ::close(dfd);
  if (failed) throw CheckpointError("cannot sync the folder of " + path + ": " + why);
}

void append_file(const std::string& path, std::string_view bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw CheckpointError("cannot open " + path + " to append: " + errno_text());
  struct stat st;
  if (::fstat(fd, &st) != 0) {
    const std::string why = errno_text();
    ::close(fd);
    throw CheckpointError("cannot stat " + path + ": " + why);
  }
  try {
    write_all(fd, bytes.data(), bytes.size(), path);
  } catch (...) {
    (void)!::ftruncate(fd, st.st_size);  // no torn row: the file ends where it ended before
    ::close(fd);
    throw;
  }
  if (::close(fd) != 0) throw CheckpointError("cannot close " + path + ": " + errno_text());
}

FolderLock::FolderLock(const std::string& folder) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) throw Error("cannot create " + folder + ": " + ec.message());
  const std::string path = folder + "/.lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error("cannot open " + path + ": " + errno_text());
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const bool busy = errno == EWOULDBLOCK;
    const std::string why = errno_text();
    char pid[32] = {0};
    const ssize_t n = ::pread(fd_, pid, sizeof pid - 1, 0);
    ::close(fd_);
    fd_ = -1;
    if (busy)
      throw Error(folder + " is in use by another hyperrl process" +
                  (n > 0 ? " (pid " + std::string(pid, static_cast<size_t>(n)) + ")" : "") +
                  "; wait for it to end or choose another run.name");
    throw Error("cannot lock " + path + ": " + why);
  }
  // the holder's pid, for the next one's message only: a failed write leaves the lock intact
  const std::string me = std::to_string(::getpid());
  if (::ftruncate(fd_, 0) == 0) (void)!::pwrite(fd_, me.data(), me.size(), 0);
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);
}

OutputSet::OutputSet(const std::string& dir, const std::string& command) {
  namespace fs = std::filesystem;
  final_ = fs::path(dir).lexically_normal();
  parent_ = final_.has_parent_path() ? final_.parent_path() : fs::path(".");
  base_ = final_.filename().string();
  std::error_code ec;
  if (fs::exists(final_, ec) && !fs::is_directory(final_, ec))
    throw Error(command + ": --out " + dir + " is a file, not a folder");
  fs::create_directories(parent_, ec);
  if (ec || ::access(parent_.c_str(), W_OK) != 0)
    throw Error(command + ": cannot write beside --out " + dir + " (its folder " +
                parent_.string() + " is missing or not writable)");
  try {
    lock_ = std::make_unique<FolderLock>((parent_ / ("." + base_ + ".lock")).string());
  } catch (const Error&) {
    throw Error(command + ": --out " + dir + " is in use by another hyperrl " + command +
                "; wait for it to end or choose another --out");
  }
  staging_ = parent_ / ("." + base_ + ".staging." + std::to_string(::getpid()));
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_, ec);
  if (ec) throw Error(command + ": cannot create " + staging_.string() + ": " + ec.message());
}

OutputSet::~OutputSet() {
  std::error_code ec;
  if (!staging_.empty()) std::filesystem::remove_all(staging_, ec);
}

void OutputSet::commit() {
  namespace fs = std::filesystem;
  std::error_code ec;  // the old set aside, the new one in, the old one removed
  const fs::path old = parent_ / ("." + base_ + ".old." + std::to_string(::getpid()));
  const bool had = fs::exists(final_, ec);
  if (had) fs::rename(final_, old);
  fs::rename(staging_, final_);
  staging_.clear();
  if (had) fs::remove_all(old, ec);
}

namespace {

// The whole file into one buffer of type Buf (std::string or std::vector<char>), sized first.
template <class Buf>
Buf read_whole(const std::string& path, uint64_t max_bytes) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw CheckpointError("cannot read " + path + ": it does not exist or is not a file");
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) throw CheckpointError("cannot read " + path + ": " + ec.message());
  if (size > max_bytes)
    throw CheckpointError(path + ": " + std::to_string(size) + " bytes, larger than the " +
                          std::to_string(max_bytes) + " this kind of file may have: not one?");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError("cannot open " + path);
  Buf out(size, '\0');
  in.read(out.data(), static_cast<std::streamsize>(size));
  if (in.gcount() != static_cast<std::streamsize>(size) || in.peek() != EOF)
    throw CheckpointError("cannot read " + path + ": it changed size while being read");
  return out;
}

}  // namespace

std::string read_file(const std::string& path, uint64_t max_bytes) {
  return read_whole<std::string>(path, max_bytes);
}

std::vector<char> read_file_bytes(const std::string& path, uint64_t max_bytes) {
  return read_whole<std::vector<char>>(path, max_bytes);
}

}  // namespace hyperrl
