// What `geoflow vocab train` reads before extracting features: image lists (one path a line) and
// the downscaling that brings multi-megapixel photographs to the scale of SLAM frames.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace geoflow::app {

// The image paths of a list file: one a line; blank lines and lines starting with '#' are
// skipped; surrounding spaces are trimmed; a relative path is taken from the list's folder.
// InputError (naming the list and the line) for an unreadable list, a line that names no
// regular file, or a list with no path at all.
std::vector<std::string> read_image_list(const std::string& list_path);

// `image` with its long side brought to at most `max_side` pixels (INTER_AREA, which averages
// rather than aliases when shrinking); the image itself when it is already small enough or
// max_side is 0 (no limit). Never enlarges.
cv::Mat downscale_to_max_side(const cv::Mat& image, int max_side);

}  // namespace geoflow::app
