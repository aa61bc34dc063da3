// Shared by the libFuzzer harnesses (docs/reliability.md): a private scratch folder per process, files
// written from fuzz input, and the one way a harness reports a broken property (abort, so libFuzzer
// keeps the input as a crash).
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace nir::fuzz {

// A folder of this process only (libFuzzer -jobs/-fork run several), on tmpfs when there is one.
inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    const char* base = std::getenv("NIR_FUZZ_TMP");
    std::filesystem::path root = base ? base : (std::filesystem::exists("/dev/shm") ? "/dev/shm" : "/tmp");
    auto d = root / ("nir-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline void WriteFile(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}
inline void WriteFile(const std::filesystem::path& path, std::string_view text) {
  WriteFile(path, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

// Splits at every occurrence of `separator` (the seed files use it to hold several files in one).
inline std::vector<std::string_view> Split(std::string_view input, std::string_view separator) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t at = input.find(separator, start);
    if (at == std::string_view::npos) break;
    parts.push_back(input.substr(start, at - start));
    start = at + separator.size();
  }
  parts.push_back(input.substr(start));
  return parts;
}

// A property of the code under test does not hold: stop with a message (libFuzzer saves the input).
[[noreturn]] inline void Broken(const std::string& what) {
  std::fprintf(stderr, "property violated: %s\n", what.c_str());
  std::abort();
}

}  // namespace nir::fuzz
