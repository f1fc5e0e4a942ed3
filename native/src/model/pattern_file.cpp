// Reading a picture file, apart from the analysis (pattern.cpp), so that a
// program that has its pictures decoded already needs no image codecs.
#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "popup/error.h"
#include "popup/pattern.h"

namespace popup {
namespace {

// The size a PNG file declares (its IHDR chunk), read before decoding so that
// a huge picture is refused without the memory to decode it; false for any
// other format.
bool png_size(std::ifstream& in, long long& width, long long& height) {
  std::array<unsigned char, 24> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  static const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (in.gcount() != static_cast<std::streamsize>(head.size()) || std::memcmp(head.data(), signature, 8) != 0 ||
      std::memcmp(head.data() + 12, "IHDR", 4) != 0)
    return false;
  auto big_endian = [&](int at) {
    return (static_cast<long long>(head[at]) << 24) | (head[at + 1] << 16) | (head[at + 2] << 8) | head[at + 3];
  };
  width = big_endian(16);
  height = big_endian(20);
  return true;
}

}  // namespace

Pattern load_pattern(const std::string& path, const PatternOptions& options) {
  const std::string quoted = "'" + path + "'";
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error("cannot read picture " + quoted + ": no such file");
  if (fs::is_directory(path, ec)) throw Error(quoted + " is a folder, not a picture");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read picture " + quoted + ": " + std::strerror(errno));
  const std::string scale_down = " pixels; the longer side may be at most " + std::to_string(options.max_side_px) +
                                 " pixels: scale it down";
  long long width = 0, height = 0;
  if (png_size(in, width, height) && std::max(width, height) > options.max_side_px)
    throw Error(quoted + " is " + std::to_string(width) + " x " + std::to_string(height) + scale_down);
  cv::Mat decoded;
  try {
    decoded = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {  // OpenCV refuses pictures of over 2^30 pixels by an assertion
    throw Error(quoted + " is too large to decode (over 2^30 pixels, or damaged); it may have at most " +
                std::to_string(options.max_side_px) + " pixels a side: scale it down");
  }
  if (decoded.empty()) throw Error(quoted + " is not a picture OpenCV can read (PNG, JPEG, TIFF, WebP, ...)");
  return analyse_picture(decoded, path, options);
}

}  // namespace popup
