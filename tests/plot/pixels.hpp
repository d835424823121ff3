// PNG pixels for the plot tests (libpng's simplified API): what a person would see where.
#pragma once

#include "support/png.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace osclab::test {

struct Rgb {
  int r = 255, g = 255, b = 255;
};

struct Pixels {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes per pixel
  Rgb at(int x, int y) const {
    if (x < 0 || y < 0 || x >= width || y >= height) return {};
    const std::uint8_t* p = &rgb[(static_cast<size_t>(y) * width + x) * 3];
    return {p[0], p[1], p[2]};
  }
};

/// Decodes a PNG file's bytes; throws std::runtime_error if it is not one.
inline Pixels decodePngPixels(const std::string& png) {
  Pixels out;
  out.rgb = osclab::test::decodePngAs(png, PNG_FORMAT_RGB, &out.width, &out.height);
  return out;
}

/// Whether some pixel within `radius` of (x, y) satisfies `pred`.
template <typename Pred>
bool anyNear(const Pixels& img, double x, double y, int radius, Pred pred) {
  const int cx = static_cast<int>(x + 0.5), cy = static_cast<int>(y + 0.5);
  for (int dy = -radius; dy <= radius; ++dy)
    for (int dx = -radius; dx <= radius; ++dx)
      if (dx * dx + dy * dy <= radius * radius && pred(img.at(cx + dx, cy + dy))) return true;
  return false;
}

// Colour classes, with room for antialiasing.
/// Dark grey to black (the arm), not a dark mix of two colours where lines cross.
inline bool isDark(Rgb c) {
  return std::max({c.r, c.g, c.b}) < 0x70 && std::max({c.r, c.g, c.b}) - std::min({c.r, c.g, c.b}) < 0x30;
}
inline bool isRed(Rgb c) { return c.r > 170 && c.g < 100 && c.b < 100; }
inline bool isGreen(Rgb c) { return c.g > 120 && c.r < 90 && c.b < 90; }
inline bool isBlue(Rgb c) { return c.b > 170 && c.r < 90 && c.g < 130; }
/// The pale axis colours of an end-effector triad (axis 0 x red, 1 y green, 2 z blue, mixed
/// with white): the axis's own channel highest, the others well above zero.
inline bool isPale(Rgb c, int axis) {
  const int own = axis == 0 ? c.r : axis == 1 ? c.g : c.b;
  const int a = axis == 0 ? c.g : c.r, b = axis == 2 ? c.g : c.b;
  return own > 180 && a > 90 && b > 90 && a < 190 && b < 190 && own - std::max(a, b) > 40;
}

}  // namespace osclab::test
