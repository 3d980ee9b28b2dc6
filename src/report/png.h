// Module "report", internal: PNG files of 8-bit RGB pictures (zlib for deflate and CRC).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace rotomill::report_internal {

// An 8-bit RGB picture, rows top to bottom.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // 3 * width * height
};

// The bytes of a PNG file (colour type 2, 8 bits, every row with the Sub filter). Deterministic.
[[nodiscard]] std::string encode_png(const Image& image);

// Decodes an 8-bit non-interlaced PNG of colour type 2 (RGB) or 6 (RGBA, alpha dropped) with any
// row filters, as ours and Chromium's screenshots are. Throws InputError naming `what` otherwise.
[[nodiscard]] Image decode_png(const std::string& bytes, const std::string& what);

}  // namespace rotomill::report_internal
