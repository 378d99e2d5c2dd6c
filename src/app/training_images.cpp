// Image lists and the long-side downscaling of `geoflow vocab train`.
#include "app/training_images.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace geoflow::app {

namespace fs = std::filesystem;

std::vector<std::string> read_image_list(const std::string& list_path) {
  std::error_code ec;
  if (!fs::is_regular_file(list_path, ec)) throw InputError(list_path, "no such image list file");
  std::ifstream in(list_path);
  if (!in) throw InputError(list_path, "cannot read the image list");
  const fs::path base = fs::path(list_path).parent_path();
  std::vector<std::string> files;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const auto last = line.find_last_not_of(" \t\r");
    const fs::path p(line.substr(first, last - first + 1));
    const fs::path file = p.is_absolute() ? p : base / p;
    if (!fs::is_regular_file(file, ec))
      throw InputError(list_path, "'" + file.string() + "' is not a file", number);
    files.push_back(file.string());
  }
  if (files.empty()) throw InputError(list_path, "the image list names no image");
  return files;
}

cv::Mat downscale_to_max_side(const cv::Mat& image, int max_side) {
  const int long_side = std::max(image.cols, image.rows);
  if (max_side <= 0 || long_side <= max_side) return image;
  const double scale = static_cast<double>(max_side) / long_side;
  // Round so that the long side comes out exactly max_side, the short side at least 1 px.
  const cv::Size size(std::max(1, static_cast<int>(std::lround(image.cols * scale))),
                      std::max(1, static_cast<int>(std::lround(image.rows * scale))));
  cv::Mat small;
  cv::resize(image, small, size, 0.0, 0.0, cv::INTER_AREA);
  return small;
}

}  // namespace geoflow::app
