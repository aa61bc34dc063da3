// PLUS command parsing and replies (see plus_commands.h for the PlusLib files followed).
#include "Streaming/plus_commands.h"

#include <algorithm>
#include <cctype>
#include <cstring>

#include "Streaming/igtl_header_v2.h"

namespace nir {
namespace {

constexpr std::size_t kCommandNameSize = 128;  // igtl_command.h IGTL_COMMAND_NAME_SIZE
constexpr std::size_t kCommandHeaderSize = 4 + kCommandNameSize + 2 + 4;

std::uint64_t GetBE(const std::uint8_t* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}
void PutBE(std::string& out, std::uint64_t v, int bytes) {
  for (int i = bytes - 1; i >= 0; --i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string XmlDecode(const std::string& text) {
  static const std::pair<const char*, char> kEntities[] = {
      {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
  std::string out;
  for (std::size_t i = 0; i < text.size();) {
    bool replaced = false;
    if (text[i] == '&') {
      for (const auto& [entity, c] : kEntities) {
        const std::size_t n = std::char_traits<char>::length(entity);
        if (text.compare(i, n, entity) == 0) {
          out.push_back(c);
          i += n;
          replaced = true;
          break;
        }
      }
    }
    if (!replaced) out.push_back(text[i++]);
  }
  return out;
}

std::string StringContent(const std::string& text) {
  std::string content;
  PutBE(content, igtl2::kIanaUsAscii, 2);
  PutBE(content, std::min<std::size_t>(text.size(), 0xffff), 2);
  content.append(text, 0, std::min<std::size_t>(text.size(), 0xffff));
  return content;
}

}  // namespace

std::string XmlEncode(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out.push_back(c);
    }
  }
  return out;
}

bool ParseCommandXml(const std::string& xml, PlusCommand& command) {
  // One element: <Command attr="value" .../> or <Command ...>...</Command>; attributes quoted with
  // " or '. Nested elements (AddCustomHeaders' <Header/>) are not needed by any command served here.
  std::size_t i = xml.find('<');
  if (i == std::string::npos) return false;
  if (xml.compare(i, 5, "<?xml") == 0) {
    i = xml.find("?>", i);
    if (i == std::string::npos) return false;
    i = xml.find('<', i);
    if (i == std::string::npos) return false;
  }
  ++i;
  std::size_t name_end = i;
  while (name_end < xml.size() && (std::isalnum(static_cast<unsigned char>(xml[name_end])) || xml[name_end] == '_'))
    ++name_end;
  if (Lower(xml.substr(i, name_end - i)) != "command") return false;  // STRCASECMP in CreatePlusCommand
  i = name_end;
  command.attributes.clear();
  while (true) {
    while (i < xml.size() && std::isspace(static_cast<unsigned char>(xml[i]))) ++i;
    if (i >= xml.size()) return false;
    if (xml[i] == '/' || xml[i] == '>') break;
    std::size_t key_end = i;
    while (key_end < xml.size() && xml[key_end] != '=' && !std::isspace(static_cast<unsigned char>(xml[key_end])))
      ++key_end;
    const std::string key = xml.substr(i, key_end - i);
    i = key_end;
    while (i < xml.size() && std::isspace(static_cast<unsigned char>(xml[i]))) ++i;
    if (i >= xml.size() || xml[i] != '=') return false;
    ++i;
    while (i < xml.size() && std::isspace(static_cast<unsigned char>(xml[i]))) ++i;
    if (i >= xml.size() || (xml[i] != '"' && xml[i] != '\'')) return false;
    const char quote = xml[i++];
    const std::size_t value_end = xml.find(quote, i);
    if (value_end == std::string::npos || key.empty()) return false;
    command.attributes[key] = XmlDecode(xml.substr(i, value_end - i));
    i = value_end + 1;
  }
  auto name = command.attributes.find("Name");
  if (name != command.attributes.end() && command.name.empty()) command.name = name->second;
  return true;
}

std::optional<PlusCommand> ParseCommandMessage(const std::uint8_t* content, std::size_t size,
                                               const std::string& device_name, std::string& reason) {
  if (size < kCommandHeaderSize) {
    reason = "COMMAND content of " + std::to_string(size) + " bytes (at least " +
             std::to_string(kCommandHeaderSize) + ")";
    return std::nullopt;
  }
  PlusCommand command;
  command.respond_with_command_message = true;
  command.device_name = device_name;
  command.id = static_cast<std::uint32_t>(GetBE(content, 4));
  const char* name = reinterpret_cast<const char*>(content + 4);
  command.name.assign(name, strnlen(name, kCommandNameSize));
  const std::size_t length = GetBE(content + 4 + kCommandNameSize + 2, 4);
  if (kCommandHeaderSize + length > size) {
    reason = "COMMAND length " + std::to_string(length) + " overruns its content";
    return std::nullopt;
  }
  command.xml.assign(reinterpret_cast<const char*>(content + kCommandHeaderSize), length);
  while (!command.xml.empty() && command.xml.back() == '\0') command.xml.pop_back();
  ParseCommandXml(command.xml, command);  // COMMAND_NAME is the command's name (PlusServer does the same)
  return command;
}

std::optional<std::string> ParseStringContent(const std::uint8_t* content, std::size_t size) {
  if (size < 4) return std::nullopt;
  const std::size_t length = GetBE(content + 2, 2);
  if (4 + length > size) return std::nullopt;
  std::string text(reinterpret_cast<const char*>(content + 4), length);
  while (!text.empty() && text.back() == '\0') text.pop_back();
  return text;
}

bool IsCommandDeviceName(const std::string& device_name) {
  return Lower(device_name.substr(0, device_name.find('_'))) == "cmd";
}

std::optional<PlusCommand> ParseStringCommand(const std::string& device_name, const std::string& text) {
  const std::size_t separator = device_name.find('_');
  if (separator == std::string::npos) return std::nullopt;
  const std::string uid = device_name.substr(separator + 1);
  // std::stoi as in PlusServer: leading digits are the uid.
  std::size_t digits = 0;
  while (digits < uid.size() && std::isdigit(static_cast<unsigned char>(uid[digits]))) ++digits;
  if (digits == 0 || digits > 9) return std::nullopt;
  PlusCommand command;
  command.respond_with_command_message = false;
  command.id = static_cast<std::uint32_t>(std::stoul(uid.substr(0, digits)));
  command.device_name = "CMD";
  command.xml = text;
  ParseCommandXml(text, command);
  return command;
}

std::string CommandReply(const PlusCommand& command, const CommandResult& result, int header_version,
                         double utc_now) {
  const int v = header_version >= 2 ? 2 : 1;
  const char* status = result.success ? "SUCCESS" : "FAIL";
  if (!command.respond_with_command_message) {
    // vtkPlusOpenIGTLinkServer::CreateIgtlMessageFromCommandResponse, "v1/v2 style command".
    const std::string xml = std::string("<CommandReply Status=\"") + status + "\" Message=\"" +
                            XmlEncode(result.message) + "\" />";
    return igtl2::EncodeContent("STRING", "ACK_" + std::to_string(command.id), utc_now, StringContent(xml), v);
  }
  // "modern style command": RTS_COMMAND, XML and metadata.
  std::string xml = "<CommandReply Name=\"" + XmlEncode(command.name) + "\" Status=\"" + status + "\"";
  if (!result.success) xml += " Error=\"" + XmlEncode(result.error) + "\"";
  xml += " Message=\"" + XmlEncode(result.message) + "\"></CommandReply>";
  std::string content;
  PutBE(content, command.id, 4);
  std::string name = command.name.substr(0, kCommandNameSize - 1);
  name.resize(kCommandNameSize, '\0');
  content += name;
  PutBE(content, igtl2::kIanaUsAscii, 2);
  PutBE(content, xml.size(), 4);
  content += xml;
  igtl2::Metadata metadata;
  if (v >= 2) {
    std::map<std::string, std::string> sorted = result.parameters;  // igtl MetaDataMap is a std::map
    sorted["Message"] = result.message;
    sorted["Status"] = status;
    if (!result.success) sorted["Error"] = result.error;
    metadata.assign(sorted.begin(), sorted.end());
  }
  return igtl2::EncodeContent("RTS_COMMAND", command.device_name, utc_now, content, v, metadata, command.id);
}

std::string MalformedCommandReply(int header_version, double utc_now) {
  // vtkPlusOpenIGTLinkServer::DataReceiverThread: QueueStringResponse(PLUS_FAIL, "ACK", ...).
  const std::string xml =
      "<CommandReply Status=\"FAIL\" Message=\"Malformed DeviceName. Expected CMD_cmdId (ex: CMD_001)\" />";
  return igtl2::EncodeContent("STRING", "ACK", utc_now, StringContent(xml), header_version >= 2 ? 2 : 1);
}

}  // namespace nir
