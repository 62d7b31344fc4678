// ZIP layout checks, CRC-32 and SHA-256 for LibTorch's archives (see archive.h).
#include "hyperrl/core/archive.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstring>

#include "hyperrl/core/error.h"

namespace hyperrl {

namespace {

constexpr uint32_t kLocalSig = 0x04034b50, kCentralSig = 0x02014b50, kEndSig = 0x06054b50,
                   kZip64EndSig = 0x06064b50, kZip64LocatorSig = 0x07064b50,
                   kDescriptorSig = 0x08074b50;
constexpr size_t kEndSize = 22, kZip64EndSize = 56, kZip64LocatorSize = 20, kLocalSize = 30,
                 kCentralSize = 46;
constexpr std::string_view kSealTag = "hyperrl-sha256:";
constexpr size_t kSealSize = 15 + 64;

// Little-endian fields of a byte view; every read is bounds-checked by the caller's `need`.
uint64_t le(std::string_view b, size_t at, int n) {
  uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[at + i]);
  return v;
}

// The end-of-central-directory record: the last one whose comment runs exactly to the end.
size_t find_end_record(std::string_view b) {
  if (b.size() < kEndSize) return std::string_view::npos;
  const size_t lowest = b.size() >= kEndSize + 0xFFFF ? b.size() - kEndSize - 0xFFFF : 0;
  for (size_t at = b.size() - kEndSize;; --at) {
    if (le(b, at, 4) == kEndSig && at + kEndSize + le(b, at + 20, 2) == b.size()) return at;
    if (at == lowest) return std::string_view::npos;
  }
}

const std::array<uint32_t, 256>& crc_table() {
  static const std::array<uint32_t, 256> t = [] {
    std::array<uint32_t, 256> x{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      x[i] = c;
    }
    return x;
  }();
  return t;
}

uint32_t rotr(uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }

// The CRC register after `bytes`, from register `c` (crc32 starts at and ends xor'ed with ~0).
uint32_t crc_update(uint32_t c, std::string_view bytes) {
  const auto& t = crc_table();
  for (const char ch : bytes) c = t[(c ^ static_cast<unsigned char>(ch)) & 0xFF] ^ (c >> 8);
  return c;
}

// What is wrong with a deflated record (RFC 1951 raw deflate), or "" when it inflates to exactly
// `usize` bytes whose CRC-32 is `crc` and its stream ends where the record does. It inflates
// through a fixed buffer: nothing grows with `usize`, so a damaged size cannot make it allocate.
std::string deflated_record_fault(std::string_view deflated, uint64_t usize, uint32_t crc) {
  z_stream zs{};
  if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) return "cannot be inflated (zlib did not start)";
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(deflated.data()));
  zs.avail_in = static_cast<uInt>(deflated.size());
  unsigned char buf[16384];
  uint32_t c = 0xFFFFFFFFu;
  uint64_t total = 0;
  int rc = Z_OK;
  while (rc == Z_OK && total <= usize) {
    zs.next_out = buf;
    zs.avail_out = sizeof buf;
    rc = inflate(&zs, Z_NO_FLUSH);
    const size_t got = sizeof buf - zs.avail_out;
    total += got;
    c = crc_update(c, std::string_view(reinterpret_cast<const char*>(buf), got));
  }  // Z_BUF_ERROR (no progress with a fresh buffer): the input ended before the last block
  const bool ended = rc == Z_STREAM_END && zs.avail_in == 0;
  inflateEnd(&zs);
  if (total > usize) return "inflates to more bytes than the directory says";
  if (!ended) return "is not one complete deflate stream";
  if (total != usize) return "inflates to fewer bytes than the directory says";
  if ((c ^ 0xFFFFFFFFu) != crc) return "has a CRC-32 that differs from the directory's";
  return "";
}

}  // namespace

uint32_t crc32(std::string_view bytes) { return crc_update(0xFFFFFFFFu, bytes) ^ 0xFFFFFFFFu; }

std::string sha256_hex(std::string_view bytes) {
  static constexpr uint32_t k[64] = {
      0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
      0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
      0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
      0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
      0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
      0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
      0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
      0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
      0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
      0xc67178f2};
  uint32_t h[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                   0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  // The message, a 1 bit, zeros to 56 mod 64, and the bit length (big-endian): block by block.
  const uint64_t n = bytes.size();
  const uint64_t padded = (n + 9 + 63) / 64 * 64;
  unsigned char block[64];
  for (uint64_t off = 0; off < padded; off += 64) {
    for (int i = 0; i < 64; ++i) {
      const uint64_t at = off + i;
      if (at < n)
        block[i] = static_cast<unsigned char>(bytes[at]);
      else if (at == n)
        block[i] = 0x80;
      else if (at >= padded - 8)
        block[i] = static_cast<unsigned char>((n * 8) >> (8 * (padded - 1 - at)));
      else
        block[i] = 0;
    }
    uint32_t w[64];
    for (int i = 0; i < 16; ++i)
      w[i] = (uint32_t{block[4 * i]} << 24) | (uint32_t{block[4 * i + 1]} << 16) |
             (uint32_t{block[4 * i + 2]} << 8) | block[4 * i + 3];
    for (int i = 16; i < 64; ++i) {
      const uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
      const uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
      w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], hh = h[7];
    for (int i = 0; i < 64; ++i) {
      const uint32_t t1 =
          hh + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) + k[i] + w[i];
      const uint32_t t2 = (rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
      hh = g;
      g = f;
      f = e;
      e = d + t1;
      d = c;
      c = b;
      b = a;
      a = t1 + t2;
    }
    h[0] += a, h[1] += b, h[2] += c, h[3] += d, h[4] += e, h[5] += f, h[6] += g, h[7] += hh;
  }
  static constexpr char hex[] = "0123456789abcdef";
  std::string out;
  for (const uint32_t v : h)
    for (int s = 28; s >= 0; s -= 4) out += hex[(v >> s) & 0xF];
  return out;
}

std::string seal_archive(std::string_view archive) {
  const size_t end = find_end_record(archive);
  if (end == std::string_view::npos)
    throw Error("seal_archive: not a ZIP archive (no end-of-central-directory record)");
  std::string out(archive.substr(0, end + kEndSize - 2));
  out += static_cast<char>(kSealSize & 0xFF);
  out += static_cast<char>(kSealSize >> 8);
  const std::string hash = sha256_hex(out);
  out += kSealTag;
  out += hash;
  return out;
}

ArchiveCheck verify_archive(std::string_view b, const std::string& what) {
  const auto corrupt = [&](const std::string& why) {
    return CheckpointError(what + ": corrupt file (" + why + ")");
  };
  const auto need = [&](uint64_t at, uint64_t n, const char* part) {
    if (at > b.size() || n > b.size() - at)
      throw corrupt(std::string(part) + " runs past the end of the file: truncated?");
  };
  ArchiveCheck out;
  const size_t end = find_end_record(b);
  if (end == std::string_view::npos)
    throw CheckpointError(what +
                          ": corrupt, truncated or not a PyTorch archive (no ZIP end record in " +
                          std::to_string(b.size()) + " bytes)");
  const size_t comment_len = le(b, end + 20, 2);
  const std::string_view comment = b.substr(end + kEndSize);
  if (comment.substr(0, kSealTag.size()) == kSealTag) {
    if (comment_len != kSealSize) throw corrupt("malformed content seal");
    const std::string want(comment.substr(kSealTag.size()));
    if (sha256_hex(b.substr(0, end + kEndSize)) != want)
      throw corrupt("SHA-256 differs from the one written with it");
    out.sealed = true;
  } else if (!comment.empty()) {
    throw corrupt("unknown archive comment: hyperrl writes none or its seal");
  }
  // The central directory, from the ZIP64 end record when there is one (LibTorch always writes
  // it), else from the classic record; both must agree where both give a value.
  uint64_t entries = le(b, end + 10, 2), cd_size = le(b, end + 12, 4),
           cd_offset = le(b, end + 16, 4);
  uint64_t cd_end_limit = end;
  if (end >= kZip64LocatorSize && le(b, end - kZip64LocatorSize, 4) == kZip64LocatorSig) {
    const size_t loc = end - kZip64LocatorSize;
    const uint64_t z = le(b, loc + 8, 8);
    if (z + kZip64EndSize != loc) throw corrupt("ZIP64 end record not where its locator says");
    if (le(b, z, 4) != kZip64EndSig || le(b, z + 4, 8) != kZip64EndSize - 12)
      throw corrupt("bad ZIP64 end record");
    const uint64_t e64 = le(b, z + 32, 8), s64 = le(b, z + 40, 8), o64 = le(b, z + 48, 8);
    if ((entries != 0xFFFF && entries != e64) || (cd_size != 0xFFFFFFFF && cd_size != s64) ||
        (cd_offset != 0xFFFFFFFF && cd_offset != o64) || le(b, z + 24, 8) != e64)
      throw corrupt("the two end records disagree");
    entries = e64, cd_size = s64, cd_offset = o64;
    cd_end_limit = z;
  }
  if (cd_offset > cd_end_limit || cd_size != cd_end_limit - cd_offset)
    throw corrupt("central directory size or offset does not fit the file");
  if (le(b, end + 4, 4) != 0 || le(b, end + 8, 2) != le(b, end + 10, 2))
    throw corrupt("multi-disk ZIP fields");
  uint64_t at = cd_offset;
  uint64_t data_end_max = 0;
  for (uint64_t i = 0; i < entries; ++i) {
    need(at, kCentralSize, "central directory");
    if (le(b, at, 4) != kCentralSig)
      throw corrupt("bad central directory entry " + std::to_string(i));
    const uint64_t flags = le(b, at + 8, 2), method = le(b, at + 10, 2), crc = le(b, at + 16, 4),
                   csize = le(b, at + 20, 4), usize = le(b, at + 24, 4),
                   name_len = le(b, at + 28, 2), extra_len = le(b, at + 30, 2),
                   comment_len2 = le(b, at + 32, 2), local = le(b, at + 42, 4);
    need(at + kCentralSize, name_len + extra_len + comment_len2, "central directory");
    const std::string_view name = b.substr(at + kCentralSize, name_len);
    if (csize == 0xFFFFFFFF || usize == 0xFFFFFFFF || local == 0xFFFFFFFF)
      throw corrupt("record '" + std::string(name) + "' uses ZIP64 sizes (4 GiB or more)");
    // Stored (0) or, for TorchScript's code records, deflated (8).
    if ((method != 0 && method != 8) || (method == 0 && csize != usize))
      throw corrupt("record '" + std::string(name) + "' has compression method " +
                    std::to_string(method) + " or sizes that disagree");
    // Its local header: the same name, method and flags, then the data.
    need(local, kLocalSize, "local header");
    if (le(b, local, 4) != kLocalSig || le(b, local + 6, 2) != flags ||
        le(b, local + 8, 2) != method || le(b, local + 26, 2) != name_len)
      throw corrupt("local header of record '" + std::string(name) + "' is damaged");
    const uint64_t lextra = le(b, local + 28, 2);
    need(local + kLocalSize, name_len + lextra, "local header");
    if (b.substr(local + kLocalSize, name_len) != name)
      throw corrupt("local header of record '" + std::string(name) + "' names another record");
    const uint64_t data = local + kLocalSize + name_len + lextra;
    need(data, csize, "record data");
    if (data + csize > cd_offset)
      throw corrupt("record '" + std::string(name) + "' overlaps the directory");
    // A stored record's CRC-32 is of its bytes, a deflated one's of what it inflates to.
    if (method == 0 && crc32(b.substr(data, csize)) != crc)
      throw corrupt("CRC-32 of record '" + std::string(name) + "' differs from the directory's");
    if (method == 8) {
      const std::string fault = deflated_record_fault(b.substr(data, csize), usize, crc);
      if (!fault.empty()) throw corrupt("deflated record '" + std::string(name) + "' " + fault);
    }
    uint64_t data_end = data + csize;
    if (flags & 0x8) {  // a data descriptor: [signature] crc, sizes (32-bit for these sizes)
      const bool sig = data_end + 4 <= b.size() && le(b, data_end, 4) == kDescriptorSig;
      const uint64_t d = data_end + (sig ? 4 : 0);
      need(d, 12, "data descriptor");
      if (le(b, d, 4) != crc || le(b, d + 4, 4) != csize || le(b, d + 8, 4) != usize)
        throw corrupt("data descriptor of record '" + std::string(name) + "' is damaged");
      data_end = d + 12;
    } else if (le(b, local + 14, 4) != crc || le(b, local + 18, 4) != csize ||
               le(b, local + 22, 4) != usize) {
      throw corrupt("local header sizes of record '" + std::string(name) + "' are damaged");
    }
    data_end_max = std::max(data_end_max, data_end);
    at += kCentralSize + name_len + extra_len + comment_len2;
  }
  if (at != cd_offset + cd_size) throw corrupt("central directory holds more than its entries");
  if (data_end_max > cd_offset) throw corrupt("records overlap the central directory");
  out.records = static_cast<int64_t>(entries);
  return out;
}

}  // namespace hyperrl
