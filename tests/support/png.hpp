// Decoding PNG files for tests that check what a person would see (libpng's simplified API).
#pragma once

#include <png.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace osclab::test {

/// A PNG's bytes decoded to `format` (PNG_FORMAT_RGB, PNG_FORMAT_RGBA, ...): row-major pixels.
/// Throws std::runtime_error if `png` is not a PNG.
inline std::vector<std::uint8_t> decodePngAs(const std::string& png, png_uint_32 format, int* width, int* height) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&image, png.data(), png.size()))
    throw std::runtime_error(std::string("not a PNG: ") + image.message);
  image.format = format;
  std::vector<std::uint8_t> pixels(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, pixels.data(), 0, nullptr)) {
    png_image_free(&image);
    throw std::runtime_error(std::string("cannot decode the PNG: ") + image.message);
  }
  *width = static_cast<int>(image.width);
  *height = static_cast<int>(image.height);
  return pixels;
}

}  // namespace osclab::test
