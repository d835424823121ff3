// A minimal zip writer (stored entries, no compression): enough for an autograder bundle, with
// Unix permissions kept (run_autograder must stay executable) and fixed timestamps, so the same
// inputs give the same bytes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace osclab::grader {

struct ZipEntry {
  std::string name;      // path inside the archive, '/'-separated
  std::string data;
  unsigned mode = 0644;  // Unix permission bits
};

/// The bytes of a zip archive holding `entries` in order. Throws std::invalid_argument for
/// names that are empty, absolute or contain "..".
std::string makeZip(const std::vector<ZipEntry>& entries);

/// CRC-32 (IEEE 802.3), as zip uses it.
std::uint32_t crc32(const std::string& data);

}  // namespace osclab::grader
