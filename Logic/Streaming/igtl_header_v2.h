// OpenIGTLink header version 2 (protocol 3): the extended header and metadata, encoded on top of
// Debian's libopenigtlink 1.11, which packs header version 1 only. This file is the one place that
// knows the byte layout (OpenIGTLink Documents/Protocol/header.md and v3_proposal.md; the same layout
// pyigtl's messages.py reads and writes). Big-endian throughout.
//
//   header (58 bytes): V uint16 | TYPE char[12] | DEVICE_NAME char[20] | TIME_STAMP uint64 |
//                      BODY_SIZE uint64 | CRC64 uint64 (ECMA-182, over the whole body)
//   body, V = 1: content
//   body, V = 2: extended header (12 bytes: EXT_HEADER_SIZE uint16 = 12, METADATA_HEADER_SIZE uint16,
//                METADATA_SIZE uint32, MESSAGE_ID uint32) | content |
//                metadata header (INDEX_COUNT uint16, then per entry KEY_SIZE uint16,
//                VALUE_ENCODING uint16 (IANA charset, 3 = US-ASCII), VALUE_SIZE uint32) |
//                metadata (key bytes, value bytes, per entry)
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace igtl {
class MessageBase;
}

namespace nir::igtl2 {

constexpr std::size_t kHeaderSize = 58;
constexpr std::size_t kExtendedHeaderSize = 12;
constexpr std::uint16_t kIanaUsAscii = 3;

using Metadata = std::vector<std::pair<std::string, std::string>>;  // in wire order

struct MessageHeader {
  std::uint16_t version = 0;
  std::string type;          // trailing NULs removed
  std::string device_name;   // trailing NULs removed
  std::uint64_t timestamp = 0;
  std::uint64_t body_size = 0;
  std::uint64_t crc = 0;
};

class ProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Header versions accepted from a peer. Versions above 2 are read with the version-2 layout (extended
// header and metadata) and answered at version 2, as PlusServer caps a client's version at its own
// (PlusLib src/PlusServer/vtkPlusOpenIGTLinkServer.cxx, DataReceiverThread).
constexpr std::uint16_t kMaxAcceptedHeaderVersion = 16;

// Reads the 58 header bytes; no validation.
MessageHeader ParseHeader(const std::uint8_t* bytes);
// Empty when the header could come from a well-behaved peer: version 1..16, a type of printable
// ASCII padded with NULs, a printable device name, a body no larger than max_body_size. Otherwise a
// short reason (used to disconnect a client that sends garbage).
std::string CheckHeader(const MessageHeader& header, std::uint64_t max_body_size);

std::uint64_t Crc64(const std::uint8_t* data, std::size_t size);

// The wire bytes of a message that libopenigtlink has already Pack()ed, with header version 1 (the
// library's bytes as they are; metadata must be empty) or 2 (extended header and metadata added,
// body size and CRC recomputed).
std::string Encode(igtl::MessageBase& packed, int header_version, const Metadata& metadata = {},
                   std::uint32_t message_id = 0);

// The wire bytes of a message whose content is already encoded (types libopenigtlink 1.11 lacks, such
// as RTS_COMMAND): header with `type`, `device_name` and `timestamp` (UTC seconds), then the body of
// `header_version` 1 or 2.
std::string EncodeContent(const std::string& type, const std::string& device_name, double timestamp,
                          const std::string& content, int header_version, const Metadata& metadata = {},
                          std::uint32_t message_id = 0);

struct ParsedBody {
  const std::uint8_t* content = nullptr;
  std::size_t content_size = 0;
  Metadata metadata;
  std::uint32_t message_id = 0;
};
// Splits a received body according to its header version (2 and above: extended header and metadata). Throws ProtocolError when the extended
// header or metadata sizes do not fit the body.
ParsedBody ParseBody(int header_version, const std::uint8_t* body, std::size_t size);

// A header version 1 rendering of a received message (header + content, CRC of the content), so that
// libopenigtlink's message classes can Unpack() the content of a version 2 message.
std::string AsHeaderV1(const MessageHeader& header, const std::uint8_t* content, std::size_t size);

}  // namespace nir::igtl2
