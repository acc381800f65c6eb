#include "actors/envs/drive/render/image.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace unthrottle::drive {

Image::Image(int width, int height, Rgb background) : width_(width), height_(height) {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("drive render: image size must be positive (got " +
                                std::to_string(width) + " x " + std::to_string(height) + ")");
  }
  rgb_.resize(static_cast<size_t>(width) * height * 3);
  for (size_t i = 0; i < rgb_.size(); i += 3) {
    rgb_[i] = background.r, rgb_[i + 1] = background.g, rgb_[i + 2] = background.b;
  }
}

Rgb Image::at(int x, int y) const {
  const size_t i = (static_cast<size_t>(y) * width_ + x) * 3;
  return {rgb_[i], rgb_[i + 1], rgb_[i + 2]};
}

void Image::Set(int x, int y, Rgb c) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
  const size_t i = (static_cast<size_t>(y) * width_ + x) * 3;
  rgb_[i] = c.r, rgb_[i + 1] = c.g, rgb_[i + 2] = c.b;
}

void Image::FillPolygon(const std::vector<PixelPoint>& polygon, Rgb c) {
  if (polygon.size() < 3) return;
  double min_y = 1e300, max_y = -1e300;
  for (const auto& p : polygon) min_y = std::min(min_y, p.y), max_y = std::max(max_y, p.y);
  const int y0 = std::max(0, static_cast<int>(std::floor(min_y)));
  const int y1 = std::min(height_ - 1, static_cast<int>(std::ceil(max_y)));
  std::vector<double> xs;
  for (int y = y0; y <= y1; ++y) {
    const double yc = y + 0.5;
    xs.clear();
    for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
      const PixelPoint& a = polygon[i];
      const PixelPoint& b = polygon[j];
      if ((a.y <= yc) == (b.y <= yc)) continue;
      xs.push_back(a.x + (yc - a.y) / (b.y - a.y) * (b.x - a.x));
    }
    std::sort(xs.begin(), xs.end());
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      const int x0 = std::max(0, static_cast<int>(std::ceil(xs[k] - 0.5)));
      const int x1 = std::min(width_ - 1, static_cast<int>(std::floor(xs[k + 1] - 0.5)));
      for (int x = x0; x <= x1; ++x) Set(x, y, c);
    }
  }
}

void Image::DrawLine(PixelPoint a, PixelPoint b, double width, Rgb c) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double length = std::sqrt(dx * dx + dy * dy);
  if (length < 1e-9) {
    FillCircle(a, width / 2, c);
    return;
  }
  const double nx = -dy / length * width / 2, ny = dx / length * width / 2;
  FillPolygon(
      {{a.x + nx, a.y + ny}, {b.x + nx, b.y + ny}, {b.x - nx, b.y - ny}, {a.x - nx, a.y - ny}}, c);
}

void Image::FillCircle(PixelPoint center, double radius, Rgb c) {
  const int x0 = static_cast<int>(std::floor(center.x - radius));
  const int x1 = static_cast<int>(std::ceil(center.x + radius));
  const int y0 = static_cast<int>(std::floor(center.y - radius));
  const int y1 = static_cast<int>(std::ceil(center.y + radius));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const double ex = x + 0.5 - center.x, ey = y + 0.5 - center.y;
      if (ex * ex + ey * ey <= radius * radius) Set(x, y, c);
    }
  }
}

void Image::Paste(const Image& other, int x, int y) {
  for (int j = 0; j < other.height(); ++j) {
    for (int i = 0; i < other.width(); ++i) Set(x + i, y + j, other.at(i, j));
  }
}

namespace {

void PutU32(std::string* out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8)
    out->push_back(static_cast<char>((v >> shift) & 0xff));
}

void Chunk(std::string* out, const char type[4], const std::string& data) {
  PutU32(out, static_cast<uint32_t>(data.size()));
  std::string body(type, 4);
  body += data;
  out->append(body);
  PutU32(out, static_cast<uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(body.data()),
                                          static_cast<uInt>(body.size()))));
}

}  // namespace

void WritePng(const Image& image, const std::string& path) {
  // Scanlines, each with filter type 0 (none).
  std::string raw;
  raw.reserve(static_cast<size_t>(image.height()) * (image.width() * 3 + 1));
  const auto& rgb = image.rgb();
  for (int y = 0; y < image.height(); ++y) {
    raw.push_back('\0');
    raw.append(
        reinterpret_cast<const char*>(rgb.data()) + static_cast<size_t>(y) * image.width() * 3,
        static_cast<size_t>(image.width()) * 3);
  }
  uLongf compressed_size = compressBound(static_cast<uLong>(raw.size()));
  std::string compressed(compressed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(compressed.data()), &compressed_size,
                reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size()),
                Z_BEST_SPEED) != Z_OK) {
    throw std::runtime_error(path + ": zlib compression failed");
  }
  compressed.resize(compressed_size);

  std::string png("\x89PNG\r\n\x1a\n", 8);
  std::string header;
  PutU32(&header, static_cast<uint32_t>(image.width()));
  PutU32(&header, static_cast<uint32_t>(image.height()));
  header +=
      std::string("\x08\x02\x00\x00\x00", 5);  // 8 bits, RGB, deflate, no filter set, no interlace
  Chunk(&png, "IHDR", header);
  Chunk(&png, "IDAT", compressed);
  Chunk(&png, "IEND", "");
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  out.write(png.data(), static_cast<std::streamsize>(png.size()));
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace unthrottle::drive
