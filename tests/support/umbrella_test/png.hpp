#pragma once
// A minimal PNG reader for what io::encode_png writes (8-bit RGB, one IDAT stream, filter 0), for
// tests that look at the pictures the program draws: checks the signature and every chunk's CRC.
// Tests that include it link ZLIB::ZLIB.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdint>
#include <string>
#include <vector>

namespace umbrella::test {

// Its own pixel type: io::Rgb names two different types in raster.hpp and step_writer.hpp, and a
// test may need both headers.
struct PngPixel {
  std::uint8_t r = 0, g = 0, b = 0;
};
struct PngImage {
  int width = 0, height = 0;
  std::vector<PngPixel> pixels;
  PngPixel& at(int x, int y) { return pixels[static_cast<std::size_t>(y) * width + x]; }
  const PngPixel& at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
};

inline std::uint32_t be32(const std::string& s, std::size_t at) {
  return (std::uint32_t(std::uint8_t(s[at])) << 24) | (std::uint32_t(std::uint8_t(s[at + 1])) << 16) |
         (std::uint32_t(std::uint8_t(s[at + 2])) << 8) | std::uint32_t(std::uint8_t(s[at + 3]));
}

inline PngImage decode_png(const std::string& png) {
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  std::size_t at = 8;
  PngImage img;
  std::string idat;
  while (at < png.size()) {
    const std::uint32_t len = be32(png, at);
    const std::string type = png.substr(at + 4, 4), data = png.substr(at + 8, len);
    uLong crc = crc32(0L, Z_NULL, 0);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(png.data() + at + 4), 4 + len);
    EXPECT_EQ(static_cast<std::uint32_t>(crc), be32(png, at + 8 + len)) << type;
    if (type == "IHDR") {
      img.width = static_cast<int>(be32(data, 0));
      img.height = static_cast<int>(be32(data, 4));
      EXPECT_EQ(data[8], 8);
      EXPECT_EQ(data[9], 2);
    } else if (type == "IDAT") {
      idat += data;
    }
    at += 12 + len;
  }
  std::string raw(static_cast<std::size_t>(img.height) * (1 + 3 * img.width), '\0');
  uLongf n = raw.size();
  EXPECT_EQ(uncompress(reinterpret_cast<Bytef*>(raw.data()), &n, reinterpret_cast<const Bytef*>(idat.data()),
                       idat.size()),
            Z_OK);
  img.pixels.resize(static_cast<std::size_t>(img.width) * img.height);
  for (int y = 0; y < img.height; ++y) {
    EXPECT_EQ(raw[y * (1 + 3 * img.width)], 0);
    for (int x = 0; x < img.width; ++x) {
      const std::size_t k = y * (1 + 3 * img.width) + 1 + 3 * x;
      img.at(x, y) = {std::uint8_t(raw[k]), std::uint8_t(raw[k + 1]), std::uint8_t(raw[k + 2])};
    }
  }
  return img;
}

}  // namespace umbrella::test
