// Image buffer, PNG output (libpng) and a built-in 5x7 pixel font for labels.
#include "teflow/viz/image.hpp"

#include <png.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"

namespace teflow {
namespace {

// Row bitmaps, 5 bits per row, most significant bit on the left.
const std::map<char, std::array<std::uint8_t, 7>>& Font() {
  static const std::map<char, std::array<std::uint8_t, 7>> font = {
      {'0', {0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e}},
      {'1', {0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e}},
      {'2', {0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f}},
      {'3', {0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e}},
      {'4', {0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02}},
      {'5', {0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e}},
      {'6', {0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e}},
      {'7', {0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
      {'8', {0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e}},
      {'9', {0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c}},
      {'a', {0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11}},
      {'b', {0x1e, 0x11, 0x11, 0x1e, 0x11, 0x11, 0x1e}},
      {'c', {0x0e, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0e}},
      {'d', {0x1c, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1c}},
      {'e', {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x1f}},
      {'f', {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x10}},
      {'g', {0x0e, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0f}},
      {'h', {0x11, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11}},
      {'i', {0x0e, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e}},
      {'j', {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0c}},
      {'k', {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}},
      {'l', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f}},
      {'m', {0x11, 0x1b, 0x15, 0x15, 0x11, 0x11, 0x11}},
      {'n', {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11}},
      {'o', {0x0e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e}},
      {'p', {0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10, 0x10}},
      {'q', {0x0e, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0d}},
      {'r', {0x1e, 0x11, 0x11, 0x1e, 0x14, 0x12, 0x11}},
      {'s', {0x0f, 0x10, 0x10, 0x0e, 0x01, 0x01, 0x1e}},
      {'t', {0x1f, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
      {'u', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e}},
      {'v', {0x11, 0x11, 0x11, 0x11, 0x11, 0x0a, 0x04}},
      {'w', {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0a}},
      {'x', {0x11, 0x11, 0x0a, 0x04, 0x0a, 0x11, 0x11}},
      {'y', {0x11, 0x11, 0x11, 0x0a, 0x04, 0x04, 0x04}},
      {'z', {0x1f, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1f}},
      {' ', {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}},
      {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c}},
      {',', {0x00, 0x00, 0x00, 0x00, 0x0c, 0x04, 0x08}},
      {':', {0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x0c, 0x00}},
      {'-', {0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00}},
      {'*', {0x00, 0x0a, 0x04, 0x1f, 0x04, 0x0a, 0x00}},
      {'/', {0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00}},
      {'%', {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03}},
      {'(', {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}},
      {')', {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}},
      {'=', {0x00, 0x00, 0x1f, 0x00, 0x1f, 0x00, 0x00}},
      {'+', {0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00}},
      {'<', {0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02}},
      {'>', {0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08}},
      {'_', {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1f}},
  };
  return font;
}

}  // namespace

Image::Image(int width, int height, Rgb fill)
    : width_(width),
      height_(height),
      pixels_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), fill) {}

void Image::Set(int x, int y, Rgb c) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
  pixels_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
          static_cast<std::size_t>(x)] = c;
}

void Image::FillRect(int x0, int y0, int x1, int y1, Rgb c) {
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) Set(x, y, c);
}

void Image::DrawLine(int x0, int y0, int x1, int y1, Rgb c, int thickness) {
  const int steps = std::max(std::abs(x1 - x0), std::abs(y1 - y0));
  const int lo = -(thickness - 1) / 2, hi = thickness / 2 + 1;
  for (int i = 0; i <= steps; ++i) {
    const int x =
        steps == 0 ? x0 : x0 + ((x1 - x0) * i + (x1 >= x0 ? steps / 2 : -steps / 2)) / steps;
    const int y =
        steps == 0 ? y0 : y0 + ((y1 - y0) * i + (y1 >= y0 ? steps / 2 : -steps / 2)) / steps;
    FillRect(x + lo, y + lo, x + hi, y + hi, c);
  }
}

void Image::Paste(const Image& other, int x, int y) {
  for (int row = 0; row < other.height(); ++row)
    for (int col = 0; col < other.width(); ++col) Set(x + col, y + row, other.At(col, row));
}

void Image::DrawText(int x, int y, const std::string& text, Rgb c, int scale) {
  int cursor = x;
  for (char raw : text) {
    const char ch = static_cast<char>(std::tolower(static_cast<unsigned char>(raw)));
    const auto it = Font().find(ch);
    for (int row = 0; row < 7; ++row) {
      const std::uint8_t bits =
          it != Font().end() ? it->second[static_cast<std::size_t>(row)] : 0x1f;
      for (int col = 0; col < 5; ++col)
        if (bits & (0x10 >> col))
          FillRect(cursor + col * scale,
                   y + row * scale,
                   cursor + (col + 1) * scale,
                   y + (row + 1) * scale,
                   c);
    }
    cursor += 6 * scale;
  }
}

namespace {

// libpng's output: appended to a string.
void AppendPngBytes(png_structp png, png_bytep data, png_size_t length) {
  static_cast<std::string*>(png_get_io_ptr(png))
      ->append(reinterpret_cast<const char*>(data), length);
}
void FlushNothing(png_structp) {}

// `rgb` (height rows of width × 3 bytes) encoded as a PNG into `out`. libpng reports an error by
// longjmp back here, so no C++ object is created between the setjmp and the libpng calls. False
// when libpng failed.
bool EncodeRgbPng(std::string& out, const png_byte* rgb, int width, int height) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, &out, AppendPngBytes, FlushNothing);
  png_set_IHDR(png,
               info,
               static_cast<png_uint_32>(width),
               static_cast<png_uint_32>(height),
               8,
               PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y)
    png_write_row(png, rgb + static_cast<std::size_t>(y) * static_cast<std::size_t>(width) * 3);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

}  // namespace

// Encoded in memory, then written like every other file (WriteFileAtomically).
void Image::WritePng(const std::string& path) const {
  std::vector<png_byte> rgb(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) *
                            3);
  for (std::size_t i = 0; i < pixels_.size(); ++i) {
    rgb[i * 3] = pixels_[i].r;
    rgb[i * 3 + 1] = pixels_[i].g;
    rgb[i * 3 + 2] = pixels_[i].b;
  }
  std::string bytes;
  if (!EncodeRgbPng(bytes, rgb.data(), width_, height_))
    throw Error("encoding the PNG " + path + " failed (libpng)");
  WriteFileAtomically(path, bytes);
}

}  // namespace teflow
