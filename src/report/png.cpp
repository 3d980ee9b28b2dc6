// SPDX-License-Identifier: GPL-3.0-or-later
// Module "report": PNG encoding and decoding (the PNG specification, chunks IHDR, IDAT, IEND).
#include "report/png.h"

#include "rotomill/errors.h"

#include <zlib.h>

#include <cstdlib>
#include <cstring>

namespace rotomill::report_internal {
namespace {

void put_u32(std::string& out, std::uint32_t v) {
  const char bytes[4] = {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                         static_cast<char>(v)};
  out.append(bytes, 4);
}

void put_chunk(std::string& out, const char type[4], const std::string& data) {
  put_u32(out, static_cast<std::uint32_t>(data.size()));
  std::string body(type, 4);
  body += data;
  out += body;
  put_u32(out, static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()))));
}

std::uint32_t get_u32(const std::string& s, std::size_t at) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data() + at);
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}

int paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

constexpr unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

}  // namespace

std::string encode_png(const Image& image) {
  const std::size_t row = 3 * static_cast<std::size_t>(image.width);
  // The Sub filter (each byte less the one a pixel to its left) suits flat-shaded pictures.
  std::string raw;
  raw.reserve((row + 1) * image.height);
  for (int y = 0; y < image.height; ++y) {
    raw += '\1';
    const std::uint8_t* line = image.rgb.data() + y * row;
    for (std::size_t i = 0; i < row; ++i) raw += static_cast<char>(i < 3 ? line[i] : static_cast<std::uint8_t>(line[i] - line[i - 3]));
  }
  // Level 2: flat-shaded pictures pack nearly as well as at the default level, in a third of the time.
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(packed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), 2) != Z_OK)
    throw Error("PNG: deflate failed");
  packed.resize(packed_size);

  std::string out(reinterpret_cast<const char*>(signature), 8);
  std::string header;
  put_u32(header, static_cast<std::uint32_t>(image.width));
  put_u32(header, static_cast<std::uint32_t>(image.height));
  header += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bits, RGB, deflate, adaptive filters, not interlaced
  put_chunk(out, "IHDR", header);
  put_chunk(out, "IDAT", packed);
  put_chunk(out, "IEND", "");
  return out;
}

Image decode_png(const std::string& bytes, const std::string& what) {
  const auto bad = [&](const std::string& why) -> Image { throw InputError(what + ": " + why); };
  if (bytes.size() < 8 || std::memcmp(bytes.data(), signature, 8) != 0) return bad("not a PNG file");
  Image image;
  int channels = 0;
  std::string idat;
  for (std::size_t at = 8; at + 12 <= bytes.size();) {
    const std::uint32_t length = get_u32(bytes, at);
    if (at + 12 + length > bytes.size()) return bad("truncated chunk");
    const std::string type = bytes.substr(at + 4, 4);
    if (type == "IHDR") {
      image.width = static_cast<int>(get_u32(bytes, at + 8));
      image.height = static_cast<int>(get_u32(bytes, at + 12));
      const int depth = static_cast<unsigned char>(bytes[at + 16]), colour = static_cast<unsigned char>(bytes[at + 17]);
      const int interlace = static_cast<unsigned char>(bytes[at + 20]);
      if (depth != 8 || (colour != 2 && colour != 6) || interlace != 0) return bad("only 8-bit RGB or RGBA, not interlaced");
      channels = colour == 2 ? 3 : 4;
    } else if (type == "IDAT") {
      idat += bytes.substr(at + 8, length);
    } else if (type == "IEND") {
      break;
    }
    at += 12 + length;
  }
  if (channels == 0 || image.width <= 0 || image.height <= 0) return bad("no image header");
  const std::size_t stride = static_cast<std::size_t>(image.width) * channels;
  uLongf raw_size = static_cast<uLongf>((stride + 1) * image.height);
  std::string raw(raw_size, '\0');
  if (uncompress(reinterpret_cast<Bytef*>(raw.data()), &raw_size, reinterpret_cast<const Bytef*>(idat.data()),
                 static_cast<uLong>(idat.size())) != Z_OK ||
      raw_size != raw.size())
    return bad("corrupt image data");
  std::vector<std::uint8_t> pixels(stride * image.height);
  for (int y = 0; y < image.height; ++y) {
    const int filter = static_cast<unsigned char>(raw[y * (stride + 1)]);
    const auto* in = reinterpret_cast<const std::uint8_t*>(raw.data() + y * (stride + 1) + 1);
    std::uint8_t* line = pixels.data() + y * stride;
    const std::uint8_t* up = y > 0 ? line - stride : nullptr;
    for (std::size_t i = 0; i < stride; ++i) {
      const int a = i >= static_cast<std::size_t>(channels) ? line[i - channels] : 0, b = up ? up[i] : 0,
                c = up && i >= static_cast<std::size_t>(channels) ? up[i - channels] : 0;
      int predicted = 0;
      switch (filter) {
        case 0: predicted = 0; break;
        case 1: predicted = a; break;
        case 2: predicted = b; break;
        case 3: predicted = (a + b) / 2; break;
        case 4: predicted = paeth(a, b, c); break;
        default: return bad("unknown row filter");
      }
      line[i] = static_cast<std::uint8_t>(in[i] + predicted);
    }
  }
  image.rgb.resize(3 * static_cast<std::size_t>(image.width) * image.height);
  for (std::size_t p = 0; p < static_cast<std::size_t>(image.width) * image.height; ++p)
    for (int k = 0; k < 3; ++k) image.rgb[3 * p + k] = pixels[p * channels + k];
  return image;
}

}  // namespace rotomill::report_internal
