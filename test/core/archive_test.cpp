// Artefact integrity (core/archive.h) against values we did not make: the CRC-32 and SHA-256
// check values published with the algorithms, and a PyTorch archive written by Python's
// torch.save (test/data/core/torch_save.pt). Every flipped byte and every truncation of a sealed
// archive must be reported as corrupt.
#include "hyperrl/core/archive.h"

#include <catch2/catch.hpp>

#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"

using namespace hyperrl;

namespace {
std::string fixture() {
  return read_file(std::string(HYPERRL_SOURCE_DIR) + "/test/data/core/torch_save.pt");
}
}  // namespace

TEST_CASE("CRC-32 and SHA-256 give their published check values", "[unit]") {
  // CRC-32/ISO-HDLC check value (the CRC catalogue's "123456789").
  CHECK(crc32("123456789") == 0xCBF43926u);
  CHECK(crc32("") == 0u);
  // FIPS 180-2 appendix B examples, and the empty message.
  CHECK(sha256_hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(sha256_hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  CHECK(sha256_hex(std::string(1000000, 'a')) ==
        "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  // Lengths around the padding boundary (55/56/64 bytes) against Python's hashlib.
  CHECK(sha256_hex(std::string(55, 'x')) ==
        "d5e285683cd4efc02d021a5c62014694958901005d6f71e89e0989fac77e4072");
  CHECK(sha256_hex(std::string(56, 'x')) ==
        "04c26261370ee7541549d16dee320c723e3fd14671e66a099afe0a377c16888e");
  CHECK(sha256_hex(std::string(64, 'x')) ==
        "7ce100971f64e7001e8fe5a51973ecdfe1ced42befe7ee8d5fd6219506b5393c");
}

TEST_CASE("a PyTorch archive passes the layout check, sealed or not", "[unit]") {
  const std::string raw = fixture();
  const ArchiveCheck c = verify_archive(raw, "fixture");
  CHECK_FALSE(c.sealed);
  CHECK(c.records == 4);
  const std::string sealed = seal_archive(raw);
  CHECK(sealed.size() == raw.size() + 79);
  const ArchiveCheck s = verify_archive(sealed, "fixture");
  CHECK(s.sealed);
  CHECK(s.records == 4);
  CHECK(seal_archive(sealed) == sealed);  // sealing twice changes nothing
  CHECK_THROWS_AS(seal_archive("not a zip"), Error);
}

TEST_CASE("every flipped byte and every truncation of a sealed archive is corrupt", "[unit]") {
  const std::string sealed = seal_archive(fixture());
  int reported = 0;
  for (size_t i = 0; i < sealed.size(); ++i) {
    for (const unsigned char mask : {0x01, 0x80}) {
      std::string b = sealed;
      b[i] = static_cast<char>(static_cast<unsigned char>(b[i]) ^ mask);
      try {
        verify_archive(b, "w.weights");
      } catch (const CheckpointError& e) {
        reported += std::string(e.what()).find("w.weights: corrupt") == 0;
      }
    }
  }
  CHECK(reported == static_cast<int>(2 * sealed.size()));
  int truncated = 0;
  for (size_t n = 0; n < sealed.size(); ++n) {
    try {
      verify_archive(std::string_view(sealed).substr(0, n), "w.weights");
    } catch (const CheckpointError& e) {
      truncated += std::string(e.what()).find("w.weights: corrupt") == 0;
    }
  }
  CHECK(truncated == static_cast<int>(sealed.size()));
}

TEST_CASE("an unsealed archive: a flipped data byte fails its record's CRC-32", "[unit]") {
  const std::string raw = fixture();
  // The bytes of the first record's data (local header at 0: 30 + name + extra).
  const auto u16 = [&](size_t at) {
    return static_cast<unsigned char>(raw[at]) | (static_cast<unsigned char>(raw[at + 1]) << 8);
  };
  const size_t data = 30 + u16(26) + u16(28);
  for (size_t i = data; i < data + 16; ++i) {
    std::string b = raw;
    b[i] ^= 0x20;
    CHECK_THROWS_WITH(verify_archive(b, "x"), Catch::Contains("CRC-32 of record"));
  }
  std::string b = raw + "trailing";
  CHECK_THROWS_WITH(verify_archive(b, "x"), Catch::Contains("corrupt"));
}

TEST_CASE("an unsealed TorchScript file: every damaged byte of its deflated code is corrupt",
          "[unit]") {
  // Written by Python's torch.jit.save (test/data/core/make_jit_save.py, not hyperrl): five
  // stored records and four deflated code records, no seal.
  const std::string raw =
      read_file(std::string(HYPERRL_SOURCE_DIR) + "/test/data/core/jit_save.pt");
  const ArchiveCheck c = verify_archive(raw, "jit");
  CHECK_FALSE(c.sealed);
  CHECK(c.records == 9);
  const auto le = [&](size_t at, int n) {
    uint64_t v = 0;
    for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(raw[at + i]);
    return v;
  };
  int deflated = 0, flips = 0, reported = 0;
  // The central directory's entries (the local headers defer their sizes to data descriptors).
  for (size_t at = raw.find("PK\1\2"); at + 46 < raw.size() && le(at, 4) == 0x02014b50;
       at += 46 + le(at + 28, 2) + le(at + 30, 2) + le(at + 32, 2)) {
    const uint64_t method = le(at + 10, 2), csize = le(at + 20, 4), local = le(at + 42, 4);
    const size_t data = local + 30 + le(local + 26, 2) + le(local + 28, 2);
    if (method == 8) {
      ++deflated;
      // Every byte but the last, whose high bits may be padding after the final block that
      // inflate never reads.
      for (size_t i = data; i + 1 < data + csize; ++i) {
        std::string b = raw;
        b[i] = static_cast<char>(static_cast<unsigned char>(b[i]) ^ 0x01);
        ++flips;
        try {
          verify_archive(b, "jit.pt");
        } catch (const CheckpointError& e) {
          reported += std::string(e.what()).find("jit.pt: corrupt file (deflated record") == 0;
        }
      }
    }
  }
  CHECK(deflated == 4);
  CHECK(flips > 800);
  CHECK(reported == flips);
}
