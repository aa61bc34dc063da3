// Header version 2 of OpenIGTLink protocol 3; layout in igtl_header_v2.h.
#include "Streaming/igtl_header_v2.h"

#include <igtlMessageBase.h>
#include <igtl_util.h>

#include <cstring>

namespace nir::igtl2 {
namespace {

void PutU16(std::string& out, std::uint16_t v) {
  out.push_back(static_cast<char>(v >> 8));
  out.push_back(static_cast<char>(v & 0xff));
}
void PutU32(std::string& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<char>((v >> shift) & 0xff));
}
void PutU64(std::string& out, std::uint64_t v) {
  for (int shift = 56; shift >= 0; shift -= 8) out.push_back(static_cast<char>((v >> shift) & 0xff));
}
void SetU64(std::string& out, std::size_t offset, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out[offset + i] = static_cast<char>((v >> (56 - 8 * i)) & 0xff);
}
std::uint64_t GetBE(const std::uint8_t* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}
std::string FixedString(const std::uint8_t* p, std::size_t n) {
  std::size_t len = 0;
  while (len < n && p[len] != 0) ++len;
  return std::string(reinterpret_cast<const char*>(p), len);
}
// Printable ASCII, then only NULs.
bool IsPaddedAscii(const std::uint8_t* p, std::size_t n, bool allow_empty) {
  std::size_t i = 0;
  while (i < n && p[i] >= 0x20 && p[i] < 0x7f) ++i;
  if (i == 0 && !allow_empty) return false;
  for (; i < n; ++i)
    if (p[i] != 0) return false;
  return true;
}

constexpr std::size_t kTypeOffset = 2, kDeviceOffset = 14, kTimestampOffset = 34,
                      kBodySizeOffset = 42, kCrcOffset = 50;

// A header-v2 body: the extended header (its size, the metadata header's and the metadata's sizes,
// the message id), the content, the metadata header (count, then per entry key size, IANA encoding,
// value size) and the metadata (keys and values) -- OpenIGTLink protocol v3, igtlMessageBase.cxx.
std::string VersionTwoBody(const std::string& content, const Metadata& metadata, std::uint32_t message_id) {
  std::string metadata_header, metadata_body;
  PutU16(metadata_header, static_cast<std::uint16_t>(metadata.size()));
  for (const auto& [key, value] : metadata) {
    PutU16(metadata_header, static_cast<std::uint16_t>(key.size()));
    PutU16(metadata_header, kIanaUsAscii);
    PutU32(metadata_header, static_cast<std::uint32_t>(value.size()));
    metadata_body += key;
    metadata_body += value;
  }
  std::string body;
  body.reserve(kExtendedHeaderSize + content.size() + metadata_header.size() + metadata_body.size());
  PutU16(body, static_cast<std::uint16_t>(kExtendedHeaderSize));
  PutU16(body, static_cast<std::uint16_t>(metadata_header.size()));
  PutU32(body, static_cast<std::uint32_t>(metadata_body.size()));
  PutU32(body, message_id);
  body += content;
  body += metadata_header;
  body += metadata_body;
  return body;
}

}  // namespace

MessageHeader ParseHeader(const std::uint8_t* bytes) {
  MessageHeader h;
  h.version = static_cast<std::uint16_t>(GetBE(bytes, 2));
  h.type = FixedString(bytes + kTypeOffset, 12);
  h.device_name = FixedString(bytes + kDeviceOffset, 20);
  h.timestamp = GetBE(bytes + kTimestampOffset, 8);
  h.body_size = GetBE(bytes + kBodySizeOffset, 8);
  h.crc = GetBE(bytes + kCrcOffset, 8);
  return h;
}

std::string CheckHeader(const MessageHeader& header, std::uint64_t max_body_size) {
  if (header.version < 1 || header.version > kMaxAcceptedHeaderVersion)
    return "header version " + std::to_string(header.version) + " (expected 1 to " +
           std::to_string(kMaxAcceptedHeaderVersion) + ")";
  std::uint8_t raw[32] = {};
  std::memcpy(raw, header.type.data(), std::min<std::size_t>(header.type.size(), 12));
  std::memcpy(raw + 12, header.device_name.data(), std::min<std::size_t>(header.device_name.size(), 20));
  if (header.type.size() > 12 || !IsPaddedAscii(raw, 12, false)) return "message type is not ASCII text";
  if (header.device_name.size() > 20 || !IsPaddedAscii(raw + 12, 20, true))
    return "device name is not ASCII text";
  if (header.body_size > max_body_size)
    return "body of " + std::to_string(header.body_size) + " bytes (limit " +
           std::to_string(max_body_size) + ")";
  if (header.version >= 2 && header.body_size < kExtendedHeaderSize)
    return "header version 2 with a body smaller than the extended header";
  return "";
}

std::uint64_t Crc64(const std::uint8_t* data, std::size_t size) {
  return crc64(const_cast<unsigned char*>(data), size, 0ULL);
}

std::string Encode(igtl::MessageBase& packed, int header_version, const Metadata& metadata,
                   std::uint32_t message_id) {
  const auto* bytes = static_cast<const char*>(packed.GetPackPointer());
  const std::size_t size = static_cast<std::size_t>(packed.GetPackSize());
  if (size < kHeaderSize) throw ProtocolError("message was not packed");
  if (header_version == 1) {
    if (!metadata.empty()) throw ProtocolError("metadata needs header version 2");
    return std::string(bytes, size);
  }
  if (header_version != 2) throw ProtocolError("unsupported header version " + std::to_string(header_version));

  std::string out(bytes, kHeaderSize);
  out[0] = 0;
  out[1] = 2;
  out += VersionTwoBody(std::string(bytes + kHeaderSize, size - kHeaderSize), metadata, message_id);
  const std::size_t body_size = out.size() - kHeaderSize;
  SetU64(out, kBodySizeOffset, body_size);
  SetU64(out, kCrcOffset,
         Crc64(reinterpret_cast<const std::uint8_t*>(out.data()) + kHeaderSize, body_size));
  return out;
}

std::string EncodeContent(const std::string& type, const std::string& device_name, double timestamp,
                          const std::string& content, int header_version, const Metadata& metadata,
                          std::uint32_t message_id) {
  if (header_version != 1 && header_version != 2)
    throw ProtocolError("unsupported header version " + std::to_string(header_version));
  if (header_version == 1 && !metadata.empty()) throw ProtocolError("metadata needs header version 2");
  std::string body;
  if (header_version == 2) {
    body = VersionTwoBody(content, metadata, message_id);
  } else {
    body = content;
  }
  std::string out;
  out.reserve(kHeaderSize + body.size());
  PutU16(out, static_cast<std::uint16_t>(header_version));
  std::string fixed_type = type.substr(0, 12), fixed_device = device_name.substr(0, 20);
  fixed_type.resize(12, '\0');
  fixed_device.resize(20, '\0');
  out += fixed_type;
  out += fixed_device;
  // OpenIGTLink time stamp: seconds since 1970 (32 bits) and fraction of a second (32 bits), as
  // igtl::TimeStamp::GetTimeStampUint64 writes it.
  const double t = timestamp < 0 ? 0.0 : timestamp;
  const auto seconds = static_cast<std::uint64_t>(t);
  const auto fraction = static_cast<std::uint64_t>((t - static_cast<double>(seconds)) * 4294967296.0);
  PutU64(out, (seconds << 32) | (fraction & 0xffffffffULL));
  PutU64(out, body.size());
  PutU64(out, Crc64(reinterpret_cast<const std::uint8_t*>(body.data()), body.size()));
  out += body;
  return out;
}

ParsedBody ParseBody(int header_version, const std::uint8_t* body, std::size_t size) {
  ParsedBody parsed;
  if (header_version < 2) {
    parsed.content = body;
    parsed.content_size = size;
    return parsed;
  }
  if (size < kExtendedHeaderSize) throw ProtocolError("body smaller than the extended header");
  const std::size_t ext_size = GetBE(body, 2);
  const std::size_t meta_header_size = GetBE(body + 2, 2);
  const std::size_t meta_size = GetBE(body + 4, 4);
  parsed.message_id = static_cast<std::uint32_t>(GetBE(body + 8, 4));
  if (ext_size < kExtendedHeaderSize || ext_size + meta_header_size + meta_size > size)
    throw ProtocolError("extended header sizes do not fit the body");
  parsed.content = body + ext_size;
  parsed.content_size = size - ext_size - meta_header_size - meta_size;
  if (meta_header_size == 0) {
    if (meta_size != 0) throw ProtocolError("metadata without a metadata header");
    return parsed;
  }
  const std::uint8_t* meta_header = parsed.content + parsed.content_size;
  if (meta_header_size < 2) throw ProtocolError("metadata header too small");
  const std::size_t count = GetBE(meta_header, 2);
  if (2 + 8 * count != meta_header_size) throw ProtocolError("metadata header size does not match its count");
  const std::uint8_t* data = meta_header + meta_header_size;
  std::size_t used = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint8_t* entry = meta_header + 2 + 8 * i;
    const std::size_t key_size = GetBE(entry, 2);
    const std::size_t value_size = GetBE(entry + 4, 4);
    if (used + key_size + value_size > meta_size) throw ProtocolError("metadata entries overrun");
    std::string key(reinterpret_cast<const char*>(data + used), key_size);
    used += key_size;
    std::string value(reinterpret_cast<const char*>(data + used), value_size);
    used += value_size;
    parsed.metadata.emplace_back(std::move(key), std::move(value));
  }
  if (used != meta_size) throw ProtocolError("metadata size does not match its entries");
  return parsed;
}

std::string AsHeaderV1(const MessageHeader& header, const std::uint8_t* content, std::size_t size) {
  std::string out;
  out.reserve(kHeaderSize + size);
  PutU16(out, 1);
  std::string type = header.type.substr(0, 12), device = header.device_name.substr(0, 20);
  type.resize(12, '\0');
  device.resize(20, '\0');
  out += type;
  out += device;
  PutU64(out, header.timestamp);
  PutU64(out, size);
  PutU64(out, Crc64(content, size));
  out.append(reinterpret_cast<const char*>(content), size);
  return out;
}

}  // namespace nir::igtl2
