// OpenIGTLink byte streams for the fuzz harnesses: random mutation breaks every CRC-64, which would
// stop each input at the CRC check. With fix_crc, each message's CRC is recomputed after mutation so
// that the parsers behind the check are reached; without it, the bytes go as they are.
#pragma once

#include <cstring>
#include <string>

#include "Streaming/igtl_header_v2.h"

namespace nir::fuzz {

inline void PutBigEndian64(std::uint8_t* out, std::uint64_t value) {
  for (int i = 7; i >= 0; --i, value >>= 8) out[i] = static_cast<std::uint8_t>(value & 0xff);
}

// Walks the stream message by message (header, body_size bytes) and rewrites each CRC field.
inline std::string FixCrcs(std::string stream) {
  std::size_t offset = 0;
  auto* bytes = reinterpret_cast<std::uint8_t*>(stream.data());
  while (stream.size() - offset >= igtl2::kHeaderSize) {
    const igtl2::MessageHeader header = igtl2::ParseHeader(bytes + offset);
    const std::size_t available = stream.size() - offset - igtl2::kHeaderSize;
    if (header.body_size > available) break;
    const auto body_size = static_cast<std::size_t>(header.body_size);
    PutBigEndian64(bytes + offset + 50, igtl2::Crc64(bytes + offset + igtl2::kHeaderSize, body_size));
    offset += igtl2::kHeaderSize + body_size;
  }
  return stream;
}

}  // namespace nir::fuzz
