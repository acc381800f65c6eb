#pragma once
// An RGB raster with the few drawing operations the top-down view needs, and a PNG writer
// (8-bit RGB, zlib-compressed, no new dependency).

#include <cstdint>
#include <string>
#include <vector>

namespace unthrottle::drive {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

struct PixelPoint {
  double x = 0;  // pixels, right
  double y = 0;  // pixels, down
};

class Image {
 public:
  Image(int width, int height, Rgb background);
  int width() const { return width_; }
  int height() const { return height_; }
  // The pixel at (x, y), which must lie inside the image.
  Rgb at(int x, int y) const;
  void Set(int x, int y, Rgb c);
  // Fills a simple polygon (even-odd rule, pixel centres).
  void FillPolygon(const std::vector<PixelPoint>& polygon, Rgb c);
  // A line `width` pixels thick.
  void DrawLine(PixelPoint a, PixelPoint b, double width, Rgb c);
  void FillCircle(PixelPoint center, double radius, Rgb c);
  // Copies `other` with its top-left corner at (x, y).
  void Paste(const Image& other, int x, int y);

  const std::vector<uint8_t>& rgb() const { return rgb_; }

 private:
  int width_, height_;
  std::vector<uint8_t> rgb_;
};

// Writes `image` as a PNG file; throws std::runtime_error naming `path` when it cannot.
void WritePng(const Image& image, const std::string& path);

}  // namespace unthrottle::drive
