#include "actors/envs/drive/expert/npz_reader.h"

#include <zlib.h>

#include <cstring>
#include <fstream>
#include <sstream>

namespace unthrottle::drive {
namespace {

constexpr uint32_t kEndOfCentralDirectory = 0x06054b50;
constexpr uint32_t kCentralHeader = 0x02014b50;
constexpr uint32_t kLocalHeader = 0x04034b50;

[[noreturn]] void Fail(const std::string& what, const std::string& why) {
  throw std::runtime_error(what + ": " + why);
}

uint32_t U16(const std::string& b, size_t at) {
  return static_cast<uint8_t>(b[at]) | static_cast<uint8_t>(b[at + 1]) << 8;
}
uint32_t U32(const std::string& b, size_t at) { return U16(b, at) | U16(b, at + 2) << 16; }

std::string Inflate(const std::string& compressed, size_t size, const std::string& what) {
  std::string out(size, '\0');
  z_stream stream{};
  if (inflateInit2(&stream, -MAX_WBITS) != Z_OK) Fail(what, "inflateInit2 failed");
  stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(compressed.data()));
  stream.avail_in = static_cast<uInt>(compressed.size());
  stream.next_out = reinterpret_cast<Bytef*>(out.data());
  stream.avail_out = static_cast<uInt>(out.size());
  const int rc = inflate(&stream, Z_FINISH);
  const size_t produced = stream.total_out;
  inflateEnd(&stream);
  if (rc != Z_STREAM_END || produced != size) Fail(what, "corrupt DEFLATE data");
  return out;
}

// The value of `key` in a .npy header dict ("{'descr': '<f4', 'fortran_order': False, ...}").
std::string HeaderValue(const std::string& header, const std::string& key,
                        const std::string& what) {
  const size_t at = header.find("'" + key + "'");
  if (at == std::string::npos) Fail(what, "npy header lacks '" + key + "'");
  size_t start = header.find(':', at);
  if (start == std::string::npos) Fail(what, "malformed npy header");
  ++start;
  while (start < header.size() && header[start] == ' ') ++start;
  size_t end = start;
  if (header[start] == '(') {
    end = header.find(')', start);
    if (end == std::string::npos) Fail(what, "malformed npy shape");
    return header.substr(start, end - start + 1);
  }
  end = header.find_first_of(",}", start);
  return header.substr(start, end - start);
}

}  // namespace

NpyArray ParseNpy(const std::string& b, const std::string& what) {
  if (b.size() < 10 || b.compare(0, 6, "\x93NUMPY") != 0) Fail(what, "not an .npy array");
  const int major = static_cast<uint8_t>(b[6]);
  size_t header_len, offset;
  if (major == 1) {
    header_len = U16(b, 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (b.size() < 12) Fail(what, "truncated npy header");
    header_len = U32(b, 8);
    offset = 12;
  } else {
    Fail(what, "unsupported npy version " + std::to_string(major));
  }
  if (offset + header_len > b.size()) Fail(what, "truncated npy header");
  const std::string header = b.substr(offset, header_len);
  const std::string descr = HeaderValue(header, "descr", what);
  if (HeaderValue(header, "fortran_order", what) != "False") {
    Fail(what, "Fortran-ordered arrays are not supported");
  }
  std::string shape_text = HeaderValue(header, "shape", what);
  NpyArray array;
  int64_t count = 1;
  {
    std::string inner = shape_text.substr(1, shape_text.size() - 2);
    std::stringstream ss(inner);
    std::string item;
    while (std::getline(ss, item, ',')) {
      if (item.find_first_not_of(' ') == std::string::npos) continue;
      const int64_t dim = std::stoll(item);
      if (dim < 0) Fail(what, "negative dimension in shape " + shape_text);
      array.shape.push_back(dim);
      count *= dim;
    }
  }
  const size_t data_at = offset + header_len;
  size_t item_size;
  if (descr == "'<f4'") {
    item_size = 4;
  } else if (descr == "'<f8'") {
    item_size = 8;
  } else {
    Fail(what, "unsupported dtype " + descr + " (want '<f4' or '<f8')");
  }
  if (b.size() - data_at != static_cast<size_t>(count) * item_size) {
    Fail(what, "data size does not match shape " + shape_text);
  }
  array.data.resize(count);
  for (int64_t i = 0; i < count; ++i) {
    if (item_size == 4) {
      std::memcpy(&array.data[i], b.data() + data_at + 4 * i, 4);
    } else {
      double v;
      std::memcpy(&v, b.data() + data_at + 8 * i, 8);
      array.data[i] = static_cast<float>(v);
    }
  }
  return array;
}

std::map<std::string, NpyArray> ReadNpz(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "cannot open");
  const std::string b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (b.size() < 22) Fail(path, "too short for a zip archive");
  // The end-of-central-directory record: the last signature within the final 64 KiB + 22.
  size_t eocd = std::string::npos;
  for (size_t i = b.size() - 22 + 1; i-- > 0 && b.size() - i <= 65557;) {
    if (U32(b, i) == kEndOfCentralDirectory) {
      eocd = i;
      break;
    }
  }
  if (eocd == std::string::npos) Fail(path, "no zip end-of-central-directory record");
  const uint32_t entries = U16(b, eocd + 10);
  size_t at = U32(b, eocd + 16);
  std::map<std::string, NpyArray> arrays;
  for (uint32_t e = 0; e < entries; ++e) {
    if (at + 46 > b.size() || U32(b, at) != kCentralHeader) Fail(path, "corrupt central directory");
    const uint32_t method = U16(b, at + 10);
    const uint32_t crc = U32(b, at + 16);
    const uint32_t compressed_size = U32(b, at + 20);
    const uint32_t size = U32(b, at + 24);
    const uint32_t name_len = U16(b, at + 28);
    const uint32_t extra_len = U16(b, at + 30);
    const uint32_t comment_len = U16(b, at + 32);
    const uint32_t local = U32(b, at + 42);
    if (at + 46 + name_len > b.size()) Fail(path, "corrupt central directory");
    const std::string name = b.substr(at + 46, name_len);
    at += 46 + name_len + extra_len + comment_len;
    const std::string what = path + ":" + name;
    if (local + 30 > b.size() || U32(b, local) != kLocalHeader) Fail(what, "corrupt local header");
    const size_t data = local + 30 + U16(b, local + 26) + U16(b, local + 28);
    if (data + compressed_size > b.size()) Fail(what, "truncated member");
    const std::string raw = b.substr(data, compressed_size);
    std::string bytes;
    if (method == 0) {
      bytes = raw;
    } else if (method == 8) {
      bytes = Inflate(raw, size, what);
    } else {
      Fail(what, "unsupported compression method " + std::to_string(method));
    }
    const uLong actual =
        crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size()));
    if (actual != crc) Fail(what, "CRC mismatch");
    std::string key = name;
    if (key.size() > 4 && key.compare(key.size() - 4, 4, ".npy") == 0) key.resize(key.size() - 4);
    arrays.emplace(key, ParseNpy(bytes, what));
  }
  return arrays;
}

}  // namespace unthrottle::drive
