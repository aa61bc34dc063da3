// OpenIGTLink messages as a client sends them (headers v1, v2 and the v3 proposal's extended header
// and metadata; Streaming/igtl_header_v2.h): the stream is split and checked as the server's
// HandleIncoming does (CheckHeader, CRC-64, ParseBody), and the content of every message type a
// tracker server is sent (STT_TDATA, STP_TDATA, GET_STATUS, STRING, TRANSFORM, TDATA) is unpacked by libopenigtlink's classes from its header-v1 rendering, as the server does.
// First byte, bit 0: recompute each CRC after mutation (igtl_stream.h).
#include <igtlMessageHeader.h>
#include <igtl_string.h>
#include <igtl_tdata.h>
#include <igtl_transform.h>
#include <igtlStringMessage.h>
#include <igtlTrackingDataMessage.h>
#include <igtlTransformMessage.h>

#include "Streaming/igtl_header_v2.h"
#include "fuzz_support.h"
#include "igtl_stream.h"

namespace {

using nir::igtl2::MessageHeader;
using nir::igtl2::ParsedBody;

template <typename Message>
void UnpackContent(const MessageHeader& header, const ParsedBody& body) {
  const std::string v1 = nir::igtl2::AsHeaderV1(header, body.content, body.content_size);
  auto igtl_header = igtl::MessageHeader::New();
  igtl_header->InitPack();
  std::memcpy(igtl_header->GetPackPointer(), v1.data(), nir::igtl2::kHeaderSize);
  igtl_header->Unpack();
  auto message = Message::New();
  message->SetMessageHeader(igtl_header);
  message->AllocatePack();
  if (body.content_size > 0) std::memcpy(message->GetPackBodyPointer(), body.content, body.content_size);
  message->Unpack(1);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  std::string stream(reinterpret_cast<const char*>(data + 1), size - 1);
  if (data[0] & 1) stream = nir::fuzz::FixCrcs(std::move(stream));
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(stream.data());
  std::size_t offset = 0;
  while (stream.size() - offset >= nir::igtl2::kHeaderSize) {
    const MessageHeader header = nir::igtl2::ParseHeader(bytes + offset);
    if (!nir::igtl2::CheckHeader(header, 1 << 20).empty()) return 0;
    if (stream.size() - offset - nir::igtl2::kHeaderSize < header.body_size) return 0;
    const std::uint8_t* body = bytes + offset + nir::igtl2::kHeaderSize;
    const auto body_size = static_cast<std::size_t>(header.body_size);
    if (nir::igtl2::Crc64(body, body_size) != header.crc) return 0;
    ParsedBody parsed;
    try {
      parsed = nir::igtl2::ParseBody(header.version, body, body_size);
    } catch (const nir::igtl2::ProtocolError&) {
      return 0;
    }
    if (parsed.content + parsed.content_size > body + body_size || parsed.content < body)
      nir::fuzz::Broken("ParseBody content outside the body");
    offset += nir::igtl2::kHeaderSize + body_size;
    // libopenigtlink 1.11 trusts the sizes inside a content (found here: STT_TDATA shorter than 36
    // bytes, a STRING whose length field exceeds its content, both heap over-reads). Each type is
    // unpacked only under the check the server makes (or must make) before handing it to the library.
    const std::size_t n = parsed.content_size;
    const std::uint8_t* c = parsed.content;
    if (header.type == "STT_TDATA" && n >= IGTL_STT_TDATA_SIZE)
      UnpackContent<igtl::StartTrackingDataMessage>(header, parsed);
    else if (header.type == "STP_TDATA") UnpackContent<igtl::StopTrackingDataMessage>(header, parsed);
    else if (header.type == "STRING" && n >= IGTL_STRING_HEADER_SIZE &&
             IGTL_STRING_HEADER_SIZE + (std::size_t{c[2]} << 8 | c[3]) <= n)
      UnpackContent<igtl::StringMessage>(header, parsed);
    else if (header.type == "TRANSFORM" && n >= IGTL_TRANSFORM_SIZE)
      UnpackContent<igtl::TransformMessage>(header, parsed);
    else if (header.type == "TDATA") UnpackContent<igtl::TrackingDataMessage>(header, parsed);
  }
  return 0;
}
