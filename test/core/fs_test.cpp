// Atomic artefact files: the content round-trips, a replaced file is whole, a failed write leaves
// the old file and no temporary file, and the test hook sees the target mid-write.
#include "hyperrl/core/fs.h"

#include <sys/resource.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <csignal>
#include <cstdlib>
#include <filesystem>

#include "hyperrl/core/error.h"

using namespace hyperrl;
namespace fs = std::filesystem;

namespace {
std::string g_hooked;
}  // namespace

TEST_CASE("write_file_atomic replaces a file whole; failures throw and leave the old file",
          "[unit]") {
  const fs::path dir =
      fs::temp_directory_path() / ("hyperrl_fs_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "a.bin").string();
  const std::string bytes("ab\0cd\n", 6);
  write_file_atomic(path, bytes);
  CHECK(read_file(path) == bytes);
  write_file_atomic(path, "second");
  CHECK(read_file(path) == "second");
  const auto temporaries = [&] {
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir))
      n += e.path().filename().string().rfind("a.bin.tmp", 0) == 0;
    return n;
  };
  CHECK(temporaries() == 0);
  write_file_atomic(path, "");  // an empty artefact is written, not skipped
  CHECK(fs::file_size(path) == 0);
  // The hook runs between the halves with the target path.
  set_write_hook_for_testing([](const std::string& p) { g_hooked = p; });
  write_file_atomic(path, "hooked");
  set_write_hook_for_testing(nullptr);
  CHECK(g_hooked == path);
  CHECK(read_file(path) == "hooked");
  // A folder that does not exist, a target that is a folder, a missing file.
  CHECK_THROWS_AS(write_file_atomic((dir / "no" / "x").string(), "x"), CheckpointError);
  fs::create_directories(dir / "d");
  CHECK_THROWS_AS(write_file_atomic((dir / "d").string(), "x"), CheckpointError);
  for (const auto& e : fs::directory_iterator(dir))
    CHECK(e.path().filename().string().rfind("d.tmp", 0) != 0);
  CHECK(fs::is_directory(dir / "d"));
  CHECK_THROWS_AS(read_file((dir / "missing").string()), CheckpointError);
  CHECK_THROWS_AS(read_file(dir.string()), CheckpointError);
  fs::remove_all(dir);
}

TEST_CASE("a folder lock admits one holder and names it to the next", "[unit]") {
  const fs::path dir =
      fs::temp_directory_path() / ("hyperrl_lock_test_" + std::to_string(::getpid())) / "run";
  fs::remove_all(dir.parent_path());
  {
    FolderLock first(dir.string());  // creates the folder
    CHECK(fs::is_directory(dir));
    try {
      FolderLock second(dir.string());
      FAIL("a second lock on a held folder was granted");
    } catch (const Error& e) {
      const std::string msg = e.what();
      CHECK_THAT(msg, Catch::Matchers::Contains("in use by another hyperrl process"));
      CHECK_THAT(msg, Catch::Matchers::Contains("pid " + std::to_string(::getpid())));
    }
  }
  FolderLock again(dir.string());  // released with its holder
  fs::remove_all(dir.parent_path());
}

TEST_CASE("append_file: a row that does not fit is cut back, the file ends where it ended",
          "[unit]") {
  const fs::path dir =
      fs::temp_directory_path() / ("hyperrl_append_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "p.csv").string();
  append_file(path, "a,b\n");  // created when missing
  append_file(path, "1,2\n");
  CHECK(read_file(path) == "a,b\n1,2\n");
  // A full disk, for this process: files may not grow past 4096 bytes (EFBIG, as ENOSPC).
  const std::string big(4000, 'x');
  append_file(path, big + "\n");
  struct rlimit old;
  REQUIRE(::getrlimit(RLIMIT_FSIZE, &old) == 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  struct rlimit lim = old;
  lim.rlim_cur = 4096;
  REQUIRE(::setrlimit(RLIMIT_FSIZE, &lim) == 0);
  const std::string before = read_file(path);
  CHECK_THROWS_WITH(append_file(path, std::string(200, 'y') + "\n"),
                    Catch::Contains("cannot write " + path));
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, old_handler);
  CHECK(read_file(path) == before);  // part of the row was written, then cut away
  fs::remove_all(dir);
}

TEST_CASE("read_file refuses a file above its size bound before reading it", "[unit]") {
  const auto dir =
      std::filesystem::temp_directory_path() / ("hyperrl_fs_bound_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "huge.weights").string();
  write_file_atomic(path, "PK");
  std::filesystem::resize_file(path, uint64_t{1} << 30);  // sparse: 1 GiB that takes no room
  CHECK_THROWS_WITH(read_file(path, kMaxPolicyFileBytes),
                    Catch::Contains("1073741824 bytes, larger than the 268435456"));
  std::filesystem::resize_file(path, 3);
  CHECK(read_file(path, 3) == std::string("PK\0", 3));
  CHECK_THROWS_AS(read_file(path, 2), CheckpointError);
  std::filesystem::remove_all(dir);
}
