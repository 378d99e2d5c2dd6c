// Contact sheets of rendered sequences: a grid of downscaled, labelled frames (one row per
// camera or depth stream, one column per time) to check a simulation at a glance.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace geoflow {

struct ContactSheetRow {
  std::string label;           // e.g. "cam0"
  std::vector<cv::Mat> tiles;  // 8-bit gray images, or CV_32F depth (shown as gray, near = bright)
};

// Every tile is scaled to `tile_width` (keeping its aspect ratio) and labelled "<row label>
// <column label>"; rows are stacked with cv::vconcat, tiles with cv::hconcat. Columns missing
// in a row are left dark. Returns an 8-bit gray image; throws geoflow::Error when empty.
cv::Mat make_contact_sheet(const std::vector<ContactSheetRow>& rows, const std::vector<std::string>& column_labels,
                           int tile_width = 320);

// Depth (CV_32F metres, 0 = none) as an 8-bit image: 255 at min_m, 40 at max_m, 0 where invalid.
cv::Mat depth_to_gray(const cv::Mat& depth_m, double min_m = 0.3, double max_m = 8.0);

// Writes a PNG; throws geoflow::Error when it cannot.
void write_preview_png(const std::string& path, const cv::Mat& sheet);

}  // namespace geoflow
