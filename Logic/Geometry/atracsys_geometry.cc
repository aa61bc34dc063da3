// Atracsys geometry .ini reader (the IniFile / ParseIniFile rules of PlusLib's AtracsysTracker.cxx, with
// every bad value reported instead of read as 0 by strtod).
#include "Geometry/atracsys_geometry.h"

#include <cctype>
#include <filesystem>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

namespace nir {
namespace {

using Section = std::map<std::string, std::string>;

std::string Trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

const std::string* Key(const std::map<std::string, Section>& sections, const std::string& section,
                       const std::string& key) {
  auto s = sections.find(section);
  if (s == sections.end()) return nullptr;
  auto k = s->second.find(key);
  return k == s->second.end() ? nullptr : &k->second;
}

double Number(const std::map<std::string, Section>& sections, const std::string& section, const std::string& key,
              const std::string& source) {
  const std::string* text = Key(sections, section, key);
  if (!text) throw ToolFileError(source, "[" + section + "] " + key + ": missing");
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(*text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || Trim(text->substr(used)) != "" || !std::isfinite(value))
    throw ToolFileError(source, "[" + section + "] " + key + ": '" + *text + "' is not a number");
  return value;
}

std::optional<Eigen::Vector3d> Vector(const std::map<std::string, Section>& sections, const std::string& section,
                                      const char* x, const char* y, const char* z, const std::string& source) {
  if (!Key(sections, section, x) && !Key(sections, section, y) && !Key(sections, section, z)) return std::nullopt;
  return Eigen::Vector3d(Number(sections, section, x, source), Number(sections, section, y, source),
                         Number(sections, section, z, source));
}

}  // namespace

AtracsysGeometry ParseAtracsysGeometry(const std::string& text, const std::string& source) {
  std::map<std::string, Section> sections;
  std::string current;
  std::istringstream in(text);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string t = Trim(line);
    if (t.empty() || t[0] == ';' || t[0] == '#') continue;
    if (t.front() == '[') {
      if (t.back() != ']') throw ToolFileError(source, "line " + std::to_string(number) + ": unclosed section '" + t + "'");
      current = Trim(t.substr(1, t.size() - 2));
      if (sections.count(current)) throw ToolFileError(source, "[" + current + "]: given twice");
      sections[current];
      continue;
    }
    const auto equal = t.find('=');
    if (equal == std::string::npos || current.empty())
      throw ToolFileError(source, "line " + std::to_string(number) + ": expected '[section]' or 'key=value'");
    sections[current][Trim(t.substr(0, equal))] = Trim(t.substr(equal + 1));
  }
  if (!sections.count("geometry")) throw ToolFileError(source, "[geometry]: missing (not an Atracsys geometry file)");
  AtracsysGeometry geometry;
  const double count = Number(sections, "geometry", "count", source);
  if (count != std::floor(count) || count < 3 || count > 100)
    throw ToolFileError(source, "[geometry] count: expected 3 to 100 fiducials");
  if (Key(sections, "geometry", "id")) geometry.id = static_cast<int>(Number(sections, "geometry", "id", source));
  for (int i = 0; i < static_cast<int>(count); ++i) {
    const std::string name = "fiducial" + std::to_string(i);
    if (!sections.count(name)) throw ToolFileError(source, "[" + name + "]: missing ([geometry] count is " +
                                                               std::to_string(static_cast<int>(count)) + ")");
    geometry.fiducials.emplace_back(Number(sections, name, "x", source), Number(sections, name, "y", source),
                                    Number(sections, name, "z", source));
    geometry.normals.push_back(Vector(sections, name, "normalX", "normalY", "normalZ", source));
  }
  if (sections.count("pivot")) {
    geometry.tip = Eigen::Vector3d(Number(sections, "pivot", "x", source), Number(sections, "pivot", "y", source),
                                   Number(sections, "pivot", "z", source));
  } else if (sections.count("tip")) {
    geometry.tip = Vector(sections, "tip", "x", "y", "z", source);  // [tip] may give only a normal
  }
  return geometry;
}

AtracsysGeometry LoadAtracsysGeometry(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ToolFileError(path, "cannot open Atracsys geometry file");
  std::stringstream text;
  text << in.rdbuf();
  return ParseAtracsysGeometry(text.str(), path);
}

ToolDefinition AtracsysGeometryToTool(const AtracsysGeometry& geometry, const std::string& name,
                                      const std::string& source) {
  nlohmann::json j;
  j["name"] = name;
  j["markers"] = nlohmann::json::array();
  for (const auto& m : geometry.fiducials) j["markers"].push_back({m.x(), m.y(), m.z()});
  if (geometry.tip) j["tip"] = {geometry.tip->x(), geometry.tip->y(), geometry.tip->z()};
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  bool all = !geometry.normals.empty();
  for (const auto& n : geometry.normals) {
    if (!n || n->norm() < 1e-9) {
      all = false;
      break;
    }
    sum += n->normalized();
  }
  if (all && sum.norm() > 1e-6) {
    const Eigen::Vector3d mean = sum.normalized();
    bool agree = true;
    for (const auto& n : geometry.normals) agree = agree && n->normalized().dot(mean) > 0.0;
    if (agree) j["facing"] = {mean.x(), mean.y(), mean.z()};
  }
  return ParseToolDefinition(j, source);
}

std::string AtracsysToolName(const std::string& path, bool has_tip) {
  const std::size_t limit = has_tip ? 7 : 11;
  std::vector<std::string> words(1);
  for (char c : std::filesystem::path(path).stem().string()) {
    if (std::isalnum(static_cast<unsigned char>(c))) words.back() += c;
    else if (!words.back().empty()) words.emplace_back();
  }
  if (words.back().empty()) words.pop_back();
  std::string joined;
  for (const auto& w : words) joined += w;
  const auto fits = [&](const std::string& name) { return name.size() <= limit && IsValidToolName(name); };
  if (fits(joined)) return joined;
  for (auto w = words.rbegin(); w != words.rend(); ++w)
    if (fits(*w)) return *w;
  if (fits(joined.substr(0, limit))) return joined.substr(0, limit);
  throw ToolFileError(path, "the file name makes no tool name: give --name (letters and digits, starting with a "
                            "letter, at most " + std::to_string(limit) + " characters" +
                            (has_tip ? " for a tool with a tip" : "") + ")");
}

}  // namespace nir
