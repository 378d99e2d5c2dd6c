#include "features/patch_alignment.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <cmath>
#include <string>
#include <vector>

#include "common/error.h"

namespace geoflow {
namespace {

// Bilinear sample of an 8-bit image; false outside [0, w-1] x [0, h-1]. Written by hand: the
// samples lie on a rotated, scaled grid (cv::remap would need two maps per patch) and there are
// only ~100 of them per track.
bool sample(const cv::Mat& image, double u, double v, double* out) {
  if (!(u >= 0.0 && v >= 0.0 && u <= image.cols - 1.0 && v <= image.rows - 1.0)) return false;
  const int u0 = std::min(static_cast<int>(u), image.cols - 2);
  const int v0 = std::min(static_cast<int>(v), image.rows - 2);
  const double a = u - u0, b = v - v0;
  const uint8_t* r0 = image.ptr<uint8_t>(v0) + u0;
  const uint8_t* r1 = image.ptr<uint8_t>(v0 + 1) + u0;
  *out = (1.0 - b) * ((1.0 - a) * r0[0] + a * r0[1]) + b * ((1.0 - a) * r1[0] + a * r1[1]);
  return true;
}

// The m x m patch of `image` centred on uv (offsets -m/2 + 0.5 .. m/2 - 0.5), row-major; false
// when a sample leaves the image.
bool sample_patch(const cv::Mat& image, const Eigen::Vector2d& uv, int m, std::vector<double>* out) {
  out->resize(static_cast<std::size_t>(m * m));
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < m; ++c) {
      const double du = c - 0.5 * m + 0.5, dv = r - 0.5 * m + 0.5;  // exact half-integers
      if (!sample(image, uv.x() + du, uv.y() + dv, &(*out)[r * m + c])) return false;
    }
  }
  return true;
}

void check_image(const cv::Mat& image, const char* what) {
  if (image.type() != CV_8UC1 || image.cols < 2 || image.rows < 2)
    throw Error(std::string("patch alignment: the ") + what + " image is not 8-bit gray");
}

}  // namespace

bool predict_patch_warp(const CameraModel& anchor_model, const CameraModel& current_model,
                        const Eigen::Vector2d& uv_anchor, double range_m,
                        const SE3& T_cur_anchor, Eigen::Matrix2d* A_cur_anchor,
                        Eigen::Vector2d* uv_cur) {
  if (!(range_m > 0.0) || !std::isfinite(range_m)) return false;
  auto to_current = [&](const Eigen::Vector2d& uv, Eigen::Vector2d* out) {
    Eigen::Vector3d f;
    if (!anchor_model.unproject(uv, &f)) return false;
    return current_model.project(T_cur_anchor * (range_m * f), out);
  };
  if (!to_current(uv_anchor, uv_cur)) return false;
  // Central differences over one pixel: the warp is smooth at that scale.
  for (int axis = 0; axis < 2; ++axis) {
    Eigen::Vector2d d = Eigen::Vector2d::Zero();
    d[axis] = 1.0;
    Eigen::Vector2d plus, minus;
    if (!to_current(uv_anchor + d, &plus) || !to_current(uv_anchor - d, &minus)) return false;
    A_cur_anchor->col(axis) = 0.5 * (plus - minus);
  }
  return A_cur_anchor->allFinite();
}

bool warp_within_range(const Eigen::Matrix2d& A_cur_anchor, double min_scale, double max_scale) {
  const Eigen::Vector2d s = Eigen::JacobiSVD<Eigen::Matrix2d>(A_cur_anchor).singularValues();
  return s.minCoeff() >= min_scale && s.maxCoeff() <= max_scale;
}

const char* patch_alignment_name(PatchAlignment result) {
  switch (result) {
    case PatchAlignment::kAligned: return "aligned";
    case PatchAlignment::kOutOfImage: return "out of image";
    case PatchAlignment::kFlat: return "flat";
    case PatchAlignment::kDiverged: return "diverged";
    case PatchAlignment::kPoorMatch: return "poor match";
  }
  return "?";
}

PatchAlignment align_warped_patch(const cv::Mat& anchor_image, const Eigen::Vector2d& uv_anchor,
                                  const Eigen::Matrix2d& A_cur_anchor,
                                  const cv::Mat& current_image,
                                  const PatchAlignmentOptions& options, Eigen::Vector2d* uv_cur) {
  check_image(anchor_image, "anchor");
  check_image(current_image, "current");
  const int h = options.half_size;
  if (h < 1) throw Error("patch alignment: half_size must be at least 1");
  if (std::abs(A_cur_anchor.determinant()) < 1e-9) return PatchAlignment::kDiverged;
  const Eigen::Matrix2d A_inv = A_cur_anchor.inverse();

  // The template on the current pixel grid, offsets -h-0.5 .. h+0.5 (one ring more than the
  // patch, for central-difference gradients).
  const int n = 2 * h + 2;
  std::vector<double> tpl(static_cast<std::size_t>(n * n));
  auto offset = [h](int i) { return i - h - 0.5; };
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const Eigen::Vector2d p = uv_anchor + A_inv * Eigen::Vector2d(offset(c), offset(r));
      if (!sample(anchor_image, p.x(), p.y(), &tpl[r * n + c])) return PatchAlignment::kOutOfImage;
    }
  }
  // Inverse compositional: the Jacobian [gx, gy, 1] of the template and its Gauss-Newton
  // matrix are fixed; each step samples the current image once.
  const int m = 2 * h;
  std::vector<Eigen::Vector3d> J(static_cast<std::size_t>(m * m));
  std::vector<double> t_in(J.size());
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < m; ++c) {
      const int i = (r + 1) * n + (c + 1);
      const Eigen::Vector3d j(0.5 * (tpl[i + 1] - tpl[i - 1]), 0.5 * (tpl[i + n] - tpl[i - n]), 1.0);
      J[r * m + c] = j;
      t_in[r * m + c] = tpl[i];
      H += j * j.transpose();
    }
  }
  // Gradient energy per pixel (8-bit units squared) below which the position is not fixed.
  const double ha = H(0, 0), hb = H(0, 1), hc = H(1, 1);
  const double min_eigen = 0.5 * (ha + hc) - std::sqrt(0.25 * (ha - hc) * (ha - hc) + hb * hb);
  if (min_eigen < 1.0 * m * m) return PatchAlignment::kFlat;
  const Eigen::LDLT<Eigen::Matrix3d> solver(H);

  const Eigen::Vector2d start = *uv_cur;
  Eigen::Vector2d uv = start;
  std::vector<double> img;
  bool converged = false;
  for (int it = 0; it < options.max_iterations; ++it) {
    if (!sample_patch(current_image, uv, m, &img)) return PatchAlignment::kOutOfImage;
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < img.size(); ++i) b += J[i] * (img[i] - t_in[i]);
    // Solves for the template shift and the (total) brightness offset; the template's centre
    // is then at uv - shift.
    const Eigen::Vector3d x = solver.solve(b);
    uv -= x.head<2>();
    if (!uv.allFinite() || (uv - start).norm() > options.max_shift_px)
      return PatchAlignment::kDiverged;
    if (x.head<2>().norm() < options.epsilon_px) {
      converged = true;
      break;
    }
  }
  if (!converged) return PatchAlignment::kDiverged;

  // Zero-mean normalised cross-correlation at the final position.
  if (!sample_patch(current_image, uv, m, &img)) return PatchAlignment::kOutOfImage;
  double si = 0.0, st = 0.0;
  for (std::size_t i = 0; i < img.size(); ++i) {
    si += img[i];
    st += t_in[i];
  }
  si /= static_cast<double>(img.size());
  st /= static_cast<double>(img.size());
  double sit = 0.0, sii = 0.0, stt = 0.0;
  for (std::size_t i = 0; i < img.size(); ++i) {
    sit += (img[i] - si) * (t_in[i] - st);
    sii += (img[i] - si) * (img[i] - si);
    stt += (t_in[i] - st) * (t_in[i] - st);
  }
  if (!(sii > 0.0 && stt > 0.0) || sit / std::sqrt(sii * stt) < options.min_zncc)
    return PatchAlignment::kPoorMatch;
  *uv_cur = uv;
  return PatchAlignment::kAligned;
}

}  // namespace geoflow
