// The io readers take a path: the fuzz input goes to a per-process scratch
// file (rewritten for every input) and its path is handed to the reader.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace rtfgo::fuzz {

// Removed when the process exits normally.
struct ScratchFile {
  std::string path =
      (std::filesystem::temp_directory_path() / ("rtfgo-fuzz-" + std::to_string(::getpid()) + ".txt")).string();
  ~ScratchFile() { std::remove(path.c_str()); }
};

inline const std::string& scratchPath() {
  static const ScratchFile file;
  return file.path;
}

// Writes the input to scratchPath(); false if it could not.
inline bool writeScratch(const std::uint8_t* data, std::size_t size) {
  std::FILE* f = std::fopen(scratchPath().c_str(), "wb");
  if (f == nullptr) return false;
  const bool ok = std::fwrite(data, 1, size, f) == size;
  return std::fclose(f) == 0 && ok;
}

}  // namespace rtfgo::fuzz
