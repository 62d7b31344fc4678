// Integrity of the artefacts LibTorch reads (weights, checkpoints, TorchScript): all three are
// PyTorch archives, i.e. ZIP files of records (PKWARE APPNOTE 6.3.x). hyperrl seals each
// one it writes with a SHA-256 of the whole file, kept in the ZIP archive comment (the last field
// of a ZIP file, which PyTorch, Python's zipfile and unzip ignore), and checks every archive before
// LibTorch parses a byte of it: the layout (end records, central directory, local headers, every
// offset inside the file), each record's CRC-32 against the central directory (a deflated record's
// once inflated, with zlib), and the seal when there is one. A flipped or missing byte is then a
// clear "corrupt" error, never a LibTorch crash.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace hyperrl {

/// CRC-32 as ZIP uses it (ISO-HDLC: reflected polynomial 0xEDB88320, init and xor-out ~0).
uint32_t crc32(std::string_view bytes);

/// SHA-256 (FIPS 180-4) of `bytes` as 64 lowercase hex digits.
std::string sha256_hex(std::string_view bytes);

/// `archive` (a ZIP file with an empty archive comment, as LibTorch writes it, or one sealed
/// before) with its archive comment set to "hyperrl-sha256:" + the SHA-256 of every byte before
/// the comment (the comment-length field included). Throws hyperrl::Error if it is not a ZIP file.
std::string seal_archive(std::string_view archive);

struct ArchiveCheck {
  bool sealed = false;  ///< false: an archive written before the seal existed (CRC-32s checked)
  int64_t records = 0;
};

/// Checks `bytes` as described above. Throws hyperrl::CheckpointError naming `what` ("<what>:
/// corrupt ...") on the first fault. Archives of 4 GiB or more (ZIP64 sizes in the central
/// directory) are refused: hyperrl's artefacts are far smaller. Records are stored (all tensor
/// data) or deflated (TorchScript's code); a deflated one must be a single deflate stream that
/// inflates to its directory size and CRC-32, so damaged code is reported before TorchScript
/// compiles it.
ArchiveCheck verify_archive(std::string_view bytes, const std::string& what);

}  // namespace hyperrl
