// Header v2 encoding checked against the byte layout of OpenIGTLink's header.md / v3 proposal
// (hand-derived sizes and offsets) and against libopenigtlink, which must read back the content.
#include "Streaming/igtl_header_v2.h"

#include <gtest/gtest.h>
#include <igtlMessageHeader.h>
#include <igtlTransformMessage.h>

#include <cstring>

namespace nir::igtl2 {
namespace {

std::uint64_t BE(const std::string& s, std::size_t offset, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | static_cast<std::uint8_t>(s[offset + i]);
  return v;
}

igtl::TransformMessage::Pointer PackedTransform() {
  auto msg = igtl::TransformMessage::New();
  msg->SetDeviceName("ToolAToTracker");
  igtl::Matrix4x4 m = {{0, -1, 0, 10.5f}, {1, 0, 0, -20.25f}, {0, 0, 1, 1500}, {0, 0, 0, 1}};
  msg->SetMatrix(m);
  msg->Pack();
  return msg;
}

TEST(IgtlHeaderV2, Version1IsTheLibraryBytes) {
  auto msg = PackedTransform();
  const std::string bytes = Encode(*msg, 1);
  ASSERT_EQ(bytes.size(), static_cast<std::size_t>(msg->GetPackSize()));
  EXPECT_EQ(0, std::memcmp(bytes.data(), msg->GetPackPointer(), bytes.size()));
  EXPECT_EQ(BE(bytes, 0, 2), 1u);
  EXPECT_THROW(Encode(*msg, 1, {{"a", "b"}}), ProtocolError);
}

TEST(IgtlHeaderV2, Version2LayoutMatchesTheSpecification) {
  auto msg = PackedTransform();
  const Metadata metadata = {{"TransformStatus", "OK"}, {"TransformValid", "1"}};
  const std::string bytes = Encode(*msg, 2, metadata, 77);
  // Content of TRANSFORM: 12 float32 = 48 bytes. Metadata header: 2 + 8 per entry. Metadata body:
  // "TransformStatus" (15) + "OK" (2) + "TransformValid" (14) + "1" (1) = 32.
  const std::size_t body = 12 + 48 + (2 + 16) + 32;
  ASSERT_EQ(bytes.size(), 58 + body);
  EXPECT_EQ(BE(bytes, 0, 2), 2u);
  EXPECT_EQ(bytes.substr(2, 9), std::string("TRANSFORM"));
  EXPECT_EQ(bytes.substr(14, 14), std::string("ToolAToTracker"));
  EXPECT_EQ(BE(bytes, 42, 8), body);
  EXPECT_EQ(BE(bytes, 50, 8), Crc64(reinterpret_cast<const std::uint8_t*>(bytes.data()) + 58, body));
  // Extended header.
  EXPECT_EQ(BE(bytes, 58, 2), 12u);
  EXPECT_EQ(BE(bytes, 60, 2), 18u);
  EXPECT_EQ(BE(bytes, 62, 4), 32u);
  EXPECT_EQ(BE(bytes, 66, 4), 77u);
  // Content unchanged.
  EXPECT_EQ(0, std::memcmp(bytes.data() + 70, static_cast<const char*>(msg->GetPackPointer()) + 58, 48));
  // Metadata header: count, then key size, encoding (3 = US-ASCII), value size.
  const std::size_t mh = 70 + 48;
  EXPECT_EQ(BE(bytes, mh, 2), 2u);
  EXPECT_EQ(BE(bytes, mh + 2, 2), 15u);
  EXPECT_EQ(BE(bytes, mh + 4, 2), 3u);
  EXPECT_EQ(BE(bytes, mh + 6, 4), 2u);
  EXPECT_EQ(BE(bytes, mh + 10, 2), 14u);
  EXPECT_EQ(BE(bytes, mh + 14, 4), 1u);
  EXPECT_EQ(bytes.substr(mh + 18), std::string("TransformStatusOKTransformValid1"));
}

TEST(IgtlHeaderV2, ParseBodyRoundTripsAndTheLibraryReadsTheContent) {
  auto msg = PackedTransform();
  const Metadata metadata = {{"TransformStatus", "OUT_OF_VIEW"}, {"TransformValid", "0"}};
  const std::string bytes = Encode(*msg, 2, metadata, 5);
  const auto* raw = reinterpret_cast<const std::uint8_t*>(bytes.data());
  const MessageHeader header = ParseHeader(raw);
  EXPECT_EQ(header.version, 2);
  EXPECT_EQ(header.type, "TRANSFORM");
  EXPECT_EQ(header.device_name, "ToolAToTracker");
  EXPECT_EQ(CheckHeader(header, 1 << 20), "");
  const ParsedBody body = ParseBody(2, raw + 58, header.body_size);
  EXPECT_EQ(body.metadata, metadata);
  EXPECT_EQ(body.message_id, 5u);
  ASSERT_EQ(body.content_size, 48u);

  // libopenigtlink unpacks (with its own CRC check) the header-v1 rendering of the content.
  const std::string v1 = AsHeaderV1(header, body.content, body.content_size);
  auto h = igtl::MessageHeader::New();
  h->InitPack();
  std::memcpy(h->GetPackPointer(), v1.data(), 58);
  h->Unpack();
  auto t = igtl::TransformMessage::New();
  t->SetMessageHeader(h);
  t->AllocatePack();
  std::memcpy(t->GetPackBodyPointer(), v1.data() + 58, 48);
  ASSERT_TRUE(t->Unpack(1) & igtl::MessageHeader::UNPACK_BODY);
  igtl::Matrix4x4 m;
  t->GetMatrix(m);
  EXPECT_FLOAT_EQ(m[0][3], 10.5f);
  EXPECT_FLOAT_EQ(m[1][3], -20.25f);
  EXPECT_FLOAT_EQ(m[2][3], 1500.0f);
  EXPECT_FLOAT_EQ(m[1][0], 1.0f);
  EXPECT_FLOAT_EQ(m[0][1], -1.0f);
}

TEST(IgtlHeaderV2, RejectsInconsistentBodiesAndGarbageHeaders) {
  auto msg = PackedTransform();
  std::string bytes = Encode(*msg, 2, {{"k", "v"}});
  auto* raw = reinterpret_cast<const std::uint8_t*>(bytes.data());
  // Truncated body: metadata no longer fits.
  EXPECT_THROW(ParseBody(2, raw + 58, 12 + 10), ProtocolError);
  EXPECT_THROW(ParseBody(2, raw + 58, 5), ProtocolError);
  // A metadata size that overruns the body.
  std::string bad = bytes;
  bad[62 + 3] = 100;
  EXPECT_THROW(ParseBody(2, reinterpret_cast<const std::uint8_t*>(bad.data()) + 58, bad.size() - 58),
               ProtocolError);

  std::uint8_t garbage[58];
  for (int i = 0; i < 58; ++i) garbage[i] = static_cast<std::uint8_t>(0xA5 ^ (i * 37));
  EXPECT_NE(CheckHeader(ParseHeader(garbage), 1 << 20), "");
  std::string text = "GET / HTTP/1.1\r\nHost: localhost\r\n\r\n";
  text.resize(58, 'x');
  EXPECT_NE(CheckHeader(ParseHeader(reinterpret_cast<const std::uint8_t*>(text.data())), 1 << 20), "");
  MessageHeader huge = ParseHeader(raw);
  huge.body_size = 1ULL << 40;
  EXPECT_NE(CheckHeader(huge, 1 << 20), "");
  // A newer header version is not garbage: PlusServer caps it and keeps the client.
  MessageHeader v3 = ParseHeader(raw);
  v3.version = 3;
  EXPECT_EQ(CheckHeader(v3, 1 << 20), "");
  v3.version = 0;
  EXPECT_NE(CheckHeader(v3, 1 << 20), "");
  v3.version = 17;
  EXPECT_NE(CheckHeader(v3, 1 << 20), "");
}

TEST(IgtlHeaderV2, EncodeContentWritesUtcTimeAndTheSameLayout) {
  const std::string bytes = EncodeContent("RTS_COMMAND", "Dev", 1700000000.25, "abc", 2, {{"K", "V"}}, 9);
  const MessageHeader header = ParseHeader(reinterpret_cast<const std::uint8_t*>(bytes.data()));
  EXPECT_EQ(header.version, 2);
  EXPECT_EQ(header.type, "RTS_COMMAND");
  EXPECT_EQ(header.device_name, "Dev");
  EXPECT_EQ(header.timestamp, (1700000000ULL << 32) | 0x40000000ULL);  // .25 s = 2^30 / 2^32
  ASSERT_EQ(header.body_size, bytes.size() - 58);
  const auto* body = reinterpret_cast<const std::uint8_t*>(bytes.data()) + 58;
  EXPECT_EQ(Crc64(body, header.body_size), header.crc);
  const ParsedBody parsed = ParseBody(2, body, header.body_size);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(parsed.content), parsed.content_size), "abc");
  EXPECT_EQ(parsed.metadata, (Metadata{{"K", "V"}}));
  EXPECT_EQ(parsed.message_id, 9u);
  EXPECT_EQ(EncodeContent("STRING", "D", 0, "xy", 1).size(), 58u + 2u);
}

}  // namespace
}  // namespace nir::igtl2
