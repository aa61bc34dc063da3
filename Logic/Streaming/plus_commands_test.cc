// PLUS command parsing and replies, checked against the byte layout of OpenIGTLink's command.md
// (COMMAND / RTS_COMMAND) and the reply strings of PlusLib vtkPlusOpenIGTLinkServer.cxx
// (CreateIgtlMessageFromCommandResponse).
#include "Streaming/plus_commands.h"

#include <gtest/gtest.h>

#include "Streaming/igtl_header_v2.h"

namespace nir {
namespace {

std::string CommandContent(std::uint32_t id, const std::string& name, const std::string& xml) {
  std::string c;
  for (int s = 24; s >= 0; s -= 8) c.push_back(static_cast<char>((id >> s) & 0xff));
  std::string padded = name;
  padded.resize(128, '\0');
  c += padded;
  c += std::string("\x00\x03", 2);
  const auto n = static_cast<std::uint32_t>(xml.size());
  for (int s = 24; s >= 0; s -= 8) c.push_back(static_cast<char>((n >> s) & 0xff));
  return c + xml;
}

const std::uint8_t* Bytes(const std::string& s) { return reinterpret_cast<const std::uint8_t*>(s.data()); }

TEST(PlusCommands, ParsesACommandMessageAndItsXmlAttributes) {
  const std::string content =
      CommandContent(42, "StartRecording", "<Command Name=\"StartRecording\" OutputFilename='a &amp; b.mha' />");
  std::string why;
  auto command = ParseCommandMessage(Bytes(content), content.size(), "SlicerClient", why);
  ASSERT_TRUE(command) << why;
  EXPECT_TRUE(command->respond_with_command_message);
  EXPECT_EQ(command->id, 42u);
  EXPECT_EQ(command->name, "StartRecording");
  EXPECT_EQ(command->device_name, "SlicerClient");
  EXPECT_EQ(command->attributes.at("OutputFilename"), "a & b.mha");
  // A length that overruns the content is refused with a reason.
  EXPECT_FALSE(ParseCommandMessage(Bytes(content), content.size() - 5, "x", why));
  EXPECT_NE(why.find("overruns"), std::string::npos);
  EXPECT_FALSE(ParseCommandMessage(Bytes(content), 20, "x", why));
}

TEST(PlusCommands, OldStringFormNeedsCmdAndANumericUid) {
  EXPECT_TRUE(IsCommandDeviceName("CMD_17"));
  EXPECT_TRUE(IsCommandDeviceName("cmd_17"));
  EXPECT_FALSE(IsCommandDeviceName("ACK_17"));
  EXPECT_FALSE(IsCommandDeviceName("Hello"));
  auto command = ParseStringCommand("CMD_0017", "<Command Name=\"RequestChannelIds\" />");
  ASSERT_TRUE(command);
  EXPECT_FALSE(command->respond_with_command_message);
  EXPECT_EQ(command->id, 17u);
  EXPECT_EQ(command->name, "RequestChannelIds");
  EXPECT_FALSE(ParseStringCommand("CMD_abc", "<Command Name=\"X\"/>"));
  PlusCommand not_xml;
  EXPECT_FALSE(ParseCommandXml("hello", not_xml));
  EXPECT_FALSE(ParseCommandXml("<Other Name=\"X\"/>", not_xml));
}

TEST(PlusCommands, RtsCommandReplyHasPlusServersXmlAndMetadataInKeyOrder) {
  PlusCommand command;
  command.id = 7;
  command.name = "GetTransform";
  command.device_name = "SlicerClient";
  CommandResult result;
  result.success = false;
  result.message = "Command failed. See error message.";
  result.error = "GetTransform (XToTracker) Failed. Transform not found.";
  const std::string bytes = CommandReply(command, result, 2, 1.7e9);
  const igtl2::MessageHeader header = igtl2::ParseHeader(Bytes(bytes));
  EXPECT_EQ(header.version, 2);
  EXPECT_EQ(header.type, "RTS_COMMAND");
  EXPECT_EQ(header.device_name, "SlicerClient");
  EXPECT_EQ(header.timestamp >> 32, 1700000000u);  // UTC seconds
  const auto* body = Bytes(bytes) + igtl2::kHeaderSize;
  EXPECT_EQ(igtl2::Crc64(body, header.body_size), header.crc);
  const igtl2::ParsedBody parsed = igtl2::ParseBody(2, body, header.body_size);
  EXPECT_EQ(parsed.message_id, 7u);
  const std::string content(reinterpret_cast<const char*>(parsed.content), parsed.content_size);
  EXPECT_EQ(content.substr(0, 4), std::string("\0\0\0\x07", 4));
  EXPECT_EQ(std::string(content.c_str() + 4), "GetTransform");
  const std::string xml = content.substr(4 + 128 + 2 + 4);
  EXPECT_EQ(xml,
            "<CommandReply Name=\"GetTransform\" Status=\"FAIL\" Error=\"GetTransform (XToTracker) Failed. "
            "Transform not found.\" Message=\"Command failed. See error message.\"></CommandReply>");
  const igtl2::Metadata expected = {{"Error", result.error}, {"Message", result.message}, {"Status", "FAIL"}};
  EXPECT_EQ(parsed.metadata, expected);
}

TEST(PlusCommands, StringReplyIsAckWithTheUidAndEncodedMessage) {
  PlusCommand command;
  command.respond_with_command_message = false;
  command.id = 3;
  command.name = "GetTransform";
  CommandResult result;
  result.success = true;
  result.message = "GetTransform (A)<name=\"A\"/>";
  const std::string bytes = CommandReply(command, result, 1, 0.0);
  const igtl2::MessageHeader header = igtl2::ParseHeader(Bytes(bytes));
  EXPECT_EQ(header.version, 1);
  EXPECT_EQ(header.type, "STRING");
  EXPECT_EQ(header.device_name, "ACK_3");
  auto text = ParseStringContent(Bytes(bytes) + igtl2::kHeaderSize, header.body_size);
  ASSERT_TRUE(text);
  EXPECT_EQ(*text,
            "<CommandReply Status=\"SUCCESS\" Message=\"GetTransform (A)&lt;name=&quot;A&quot;/&gt;\" />");
}

}  // namespace
}  // namespace nir
