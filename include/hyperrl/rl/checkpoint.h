// Crash-safe files: write to a temporary file in the same folder, fsync, then rename over the
// target, so a reader sees either the old or the new content, never a torn file. POSIX rename(2).
#pragma once

#include <string>

namespace hyperrl::rl {

/// Writes `bytes` to `path` atomically (path + ".tmp", fsync, rename, fsync of the folder).
/// Throws hyperrl::CheckpointError on I/O failure. For crash tests only: when the environment
/// variable HYPERRL_TEST_STALL_WRITE names this path's file name, the writer stops forever after
/// writing half of the temporary file (so a test can SIGKILL it mid-checkpoint).
void write_file_atomic(const std::string& path, const std::string& bytes);

/// Reads a whole file. Throws hyperrl::CheckpointError when it cannot be read.
std::string read_file(const std::string& path);

}  // namespace hyperrl::rl
