// teflow/viz/image.hpp — a plain RGB image, PNG output, and the tiny drawing kit the viewers use.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"

namespace teflow {

struct TEFLOW_API Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

class TEFLOW_API Image {
 public:
  Image(int width, int height, Rgb fill = {255, 255, 255});
  int width() const { return width_; }
  int height() const { return height_; }
  Rgb At(int x, int y) const { return pixels_[static_cast<std::size_t>(y) * width_ + x]; }
  /// Ignores pixels outside the image.
  void Set(int x, int y, Rgb c);
  void FillRect(int x0, int y0, int x1, int y1, Rgb c);
  /// A straight line from (x0, y0) to (x1, y1), both ends included, `thickness` pixels wide.
  void DrawLine(int x0, int y0, int x1, int y1, Rgb c, int thickness = 1);
  /// Copy `other` with its top-left corner at (x, y); pixels outside this image are dropped.
  void Paste(const Image& other, int x, int y);
  /// Text in a built-in 5x7 pixel font (digits, a-z, A-Z as lower case, and " .,:-_*/%()=+<>"),
  /// `scale` pixels per font pixel; unknown characters draw as a box.
  void DrawText(int x, int y, const std::string& text, Rgb c, int scale = 2);
  /// Writes an 8-bit RGB PNG. Throws teflow::Error naming the path when it cannot.
  void WritePng(const std::string& path) const;

 private:
  int width_, height_;
  std::vector<Rgb> pixels_;
};

}  // namespace teflow
