// PLUS remote commands on the wire, both forms PlusServer accepts and answers
// (PlusLib src/PlusServer/vtkPlusOpenIGTLinkServer.cxx: DataReceiverThread and
// CreateIgtlMessageFromCommandResponse; src/PlusServer/vtkPlusCommandProcessor.cxx: QueueCommand;
// src/PlusServer/Commands/vtkPlusCommand.cxx: CMD_/ACK_ device names):
//  - COMMAND (OpenIGTLink protocol 3, what Slicer's OpenIGTLinkIF and Plus Remote send): content
//    COMMAND_ID uint32 | COMMAND_NAME char[128] | ENCODING uint16 | LENGTH uint32 | COMMAND bytes,
//    the command an XML element <Command Name="..." .../>. Answered with RTS_COMMAND (same layout,
//    same id and name, the command's device name) holding
//    <CommandReply Name="N" Status="SUCCESS|FAIL" [Error="E"] Message="M"></CommandReply> and the
//    same facts as header-v2 metadata (Message, Status, Error and the command's parameters, in key
//    order);
//  - the older STRING form: device name CMD_<uid>, the XML as the string. Answered with a STRING
//    named ACK_<uid> holding <CommandReply Status="SUCCESS|FAIL" Message="M" /> (M XML-encoded).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

namespace nir {

struct PlusCommand {
  bool respond_with_command_message = true;  // COMMAND -> RTS_COMMAND; STRING CMD_<uid> -> STRING ACK_<uid>
  std::uint32_t id = 0;
  std::string device_name;  // of the COMMAND message (RTS_COMMAND is sent under the same name)
  std::string name;         // e.g. "RequestChannelIds"; empty when the XML had none
  std::map<std::string, std::string> attributes;  // of the <Command> element, entities decoded
  std::string xml;          // the command text as received
};

// What a command did: vtkPlusCommandRTSCommandResponse's fields.
struct CommandResult {
  bool success = false;
  std::string message;  // ResultString
  std::string error;    // ErrorString (FAIL only)
  std::map<std::string, std::string> parameters;  // reply metadata (RTS_COMMAND, header v2)
};

// COMMAND content -> command. Nullopt (with a reason) when the content is too short or the lengths do
// not fit. The XML is read by ParseCommandXml.
std::optional<PlusCommand> ParseCommandMessage(const std::uint8_t* content, std::size_t size,
                                               const std::string& device_name, std::string& reason);
// STRING content (ENCODING uint16 | LENGTH uint16 | bytes) -> the string; nullopt if malformed.
std::optional<std::string> ParseStringContent(const std::uint8_t* content, std::size_t size);
// True for CMD_<anything> device names (vtkPlusCommand::IsCommandDeviceName: prefix before the first
// '_', case-insensitive).
bool IsCommandDeviceName(const std::string& device_name);
// The old form: STRING named CMD_<uid> -> command. Nullopt when <uid> is not a number
// (PlusServer answers "Malformed DeviceName. Expected CMD_cmdId (ex: CMD_001)").
std::optional<PlusCommand> ParseStringCommand(const std::string& device_name, const std::string& text);

// Reads the Name and the other attributes of a <Command .../> element into `command`. False when the
// text is not one XML element named Command.
bool ParseCommandXml(const std::string& xml, PlusCommand& command);

// The reply's wire bytes, at the client's header version (1: no metadata), stamped with `utc_now`.
std::string CommandReply(const PlusCommand& command, const CommandResult& result, int header_version,
                         double utc_now);
// The reply to an old-form command whose device name had no numeric uid.
std::string MalformedCommandReply(int header_version, double utc_now);

// vtkXMLUtilities::EncodeString with special characters encoded: & < > " ' as entities.
std::string XmlEncode(const std::string& text);

}  // namespace nir
