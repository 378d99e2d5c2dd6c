#include "sim/preview.h"

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"

namespace geoflow {

cv::Mat depth_to_gray(const cv::Mat& depth_m, double min_m, double max_m) {
  if (depth_m.type() != CV_32F) throw Error("depth_to_gray: depth must be CV_32F metres");
  cv::Mat out(depth_m.size(), CV_8UC1);
  for (int v = 0; v < depth_m.rows; ++v) {
    const float* d = depth_m.ptr<float>(v);
    uint8_t* o = out.ptr<uint8_t>(v);
    for (int u = 0; u < depth_m.cols; ++u) {
      if (!(d[u] > 0.0f)) {
        o[u] = 0;
        continue;
      }
      const double f = std::clamp((d[u] - min_m) / (max_m - min_m), 0.0, 1.0);
      o[u] = static_cast<uint8_t>(std::lround(255.0 - 215.0 * f));
    }
  }
  return out;
}

cv::Mat make_contact_sheet(const std::vector<ContactSheetRow>& rows, const std::vector<std::string>& column_labels,
                           int tile_width) {
  if (rows.empty() || tile_width < 16) throw Error("make_contact_sheet: nothing to show");
  std::size_t columns = column_labels.size();
  for (const auto& r : rows) columns = std::max(columns, r.tiles.size());
  if (columns == 0) throw Error("make_contact_sheet: nothing to show");
  // One tile height for the whole sheet: the tallest aspect ratio of any image.
  int tile_height = 16;
  for (const auto& r : rows) {
    for (const auto& t : r.tiles) {
      if (!t.empty()) tile_height = std::max(tile_height, static_cast<int>(std::lround(tile_width * static_cast<double>(t.rows) / t.cols)));
    }
  }
  std::vector<cv::Mat> stacked;
  for (const auto& r : rows) {
    std::vector<cv::Mat> line;
    for (std::size_t c = 0; c < columns; ++c) {
      cv::Mat tile(tile_height, tile_width, CV_8UC1, cv::Scalar(20));
      if (c < r.tiles.size() && !r.tiles[c].empty()) {
        cv::Mat gray = r.tiles[c].type() == CV_32F ? depth_to_gray(r.tiles[c]) : r.tiles[c];
        if (gray.type() != CV_8UC1) throw Error("make_contact_sheet: tiles must be 8-bit gray or CV_32F depth");
        const int h = std::min(tile_height, static_cast<int>(std::lround(tile_width * static_cast<double>(gray.rows) / gray.cols)));
        cv::Mat scaled;
        cv::resize(gray, scaled, cv::Size(tile_width, h), 0, 0, cv::INTER_AREA);
        scaled.copyTo(tile(cv::Rect(0, 0, tile_width, h)));
      }
      std::string label = r.label;
      if (c < column_labels.size()) label += " " + column_labels[c];
      // Dark outline under white text keeps the label readable on any texture.
      const cv::Point org(6, 18);
      cv::putText(tile, label, org, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0), 3, cv::LINE_AA);
      cv::putText(tile, label, org, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255), 1, cv::LINE_AA);
      // A one-pixel separator between tiles.
      cv::rectangle(tile, cv::Rect(0, 0, tile_width, tile_height), cv::Scalar(0), 1);
      line.push_back(tile);
    }
    cv::Mat row_image;
    cv::hconcat(line, row_image);
    stacked.push_back(row_image);
  }
  cv::Mat sheet;
  cv::vconcat(stacked, sheet);
  return sheet;
}

void write_preview_png(const std::string& path, const cv::Mat& sheet) {
  const std::filesystem::path p(path);
  std::error_code ec;
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  bool ok = false;
  try {
    ok = cv::imwrite(path, sheet);
  } catch (const cv::Exception& e) {
    throw Error("cannot write preview " + path + ": " + e.what());
  }
  if (!ok) throw Error("cannot write preview " + path + " (is the extension .png?)");
}

}  // namespace geoflow
