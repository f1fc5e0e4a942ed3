// Reading a picture file, apart from the analysis (pattern.cpp), so that a
// program that has its pictures decoded already needs no image codecs.
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "popup/error.h"
#include "popup/pattern.h"

namespace popup {

Pattern load_pattern(const std::string& path, const PatternOptions& options) {
  const std::string quoted = "'" + path + "'";
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error("cannot read picture " + quoted + ": no such file");
  if (fs::is_directory(path, ec)) throw Error(quoted + " is a folder, not a picture");
  if (!std::ifstream(path, std::ios::binary))
    throw Error("cannot read picture " + quoted + ": it cannot be opened (permissions?)");
  const cv::Mat decoded = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (decoded.empty()) throw Error(quoted + " is not a picture OpenCV can read (PNG, JPEG, TIFF, WebP, ...)");
  return analyse_picture(decoded, path, options);
}

}  // namespace popup
