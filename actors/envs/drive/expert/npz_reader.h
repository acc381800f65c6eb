#pragma once
// A small reader for NumPy .npz archives: a zip file (stored or DEFLATE members, read through
// the central directory) of .npy arrays (format 1.0-3.0, little-endian float32 or float64,
// C order). Enough for MetaDrive's PPO expert weights; not a general zip implementation
// (no ZIP64, no encryption).

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace unthrottle::drive {

struct NpyArray {
  std::vector<int64_t> shape;
  std::vector<float> data;  // row-major, converted to float32
};

// Every member of the archive at `path`, keyed by its name without ".npy". Throws
// std::runtime_error naming the file and the member on anything it cannot read (missing file,
// truncated or corrupt archive, CRC mismatch, unsupported dtype or order).
std::map<std::string, NpyArray> ReadNpz(const std::string& path);

// One .npy file held in memory; `what` names it in errors.
NpyArray ParseNpy(const std::string& bytes, const std::string& what);

}  // namespace unthrottle::drive
