// Reads the size of a PNG file from its signature and IHDR chunk (PNG spec,
// ISO/IEC 15948 sec. 5.2-5.3, 11.2.2): 8-byte signature, then the first chunk
// must be IHDR with big-endian width and height. Used to check rendered figures.
#pragma once

#include <cstdint>
#include <fstream>
#include <string>

#include "rtfgo/status.h"

namespace rtfgo::plot {

struct PngSize {
  std::uint32_t width_px = 0, height_px = 0;
};

inline Result<PngSize> readPngSize(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status(StatusCode::kIoError, "cannot open '" + path + "'");
  unsigned char b[24] = {};
  in.read(reinterpret_cast<char*>(b), sizeof(b));
  if (in.gcount() != static_cast<std::streamsize>(sizeof(b))) {
    return Status(StatusCode::kParseError, "'" + path + "' is too short for a PNG");
  }
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  for (int i = 0; i < 8; ++i) {
    if (b[i] != kSignature[i]) return Status(StatusCode::kParseError, "'" + path + "' has no PNG signature");
  }
  if (b[12] != 'I' || b[13] != 'H' || b[14] != 'D' || b[15] != 'R') {
    return Status(StatusCode::kParseError, "'" + path + "' does not start with an IHDR chunk");
  }
  auto be32 = [&](int at) {
    return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) | (std::uint32_t{b[at + 2]} << 8) |
           std::uint32_t{b[at + 3]};
  };
  PngSize s;
  s.width_px = be32(16);
  s.height_px = be32(20);
  if (s.width_px == 0 || s.height_px == 0) return Status(StatusCode::kParseError, "'" + path + "' has a zero size");
  return s;
}

}  // namespace rtfgo::plot
