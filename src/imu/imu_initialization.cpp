#include "imu/imu_initialization.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "common/error.h"
#include "geometry/so3.h"
#include "imu/imu_residual.h"
#include "imu/inertial_map.h"

namespace geoflow {
namespace {

std::string fmt(double v) { return std::to_string(v); }

ImuInitResult failure(ImuInitResult result, const std::string& reason) {
  result.success = false;
  result.failure_reason = reason;
  return result;
}

// Throws for inconsistent inputs (a caller bug, not a data condition).
void validate(const std::vector<VisualInertialKeyframe>& keyframes,
              const std::vector<PreintegratedImu>& preintegrations,
              const VisualInertialInitOptions& options) {
  const size_t n = keyframes.size();
  if (preintegrations.size() + 1 != n && !(n == 0 && preintegrations.empty())) {
    throw Error("VI initialisation: " + std::to_string(n) + " keyframes need " +
                std::to_string(n == 0 ? 0 : n - 1) + " pre-integrations, got " +
                std::to_string(preintegrations.size()));
  }
  if (!(options.gravity_magnitude > 0.0)) {
    throw Error("VI initialisation: gravity magnitude must be > 0");
  }
  for (size_t k = 0; k + 1 < n; ++k) {
    const int64_t span_ns = keyframes[k + 1].t_ns - keyframes[k].t_ns;
    if (span_ns <= 0) {
      throw Error("VI initialisation: keyframe times must increase (keyframe " +
                  std::to_string(k + 1) + ")");
    }
    const double mismatch = std::abs(preintegrations[k].dt() - 1e-9 * static_cast<double>(span_ns));
    if (mismatch > options.max_dt_mismatch_s) {
      throw Error("VI initialisation: pre-integration " + std::to_string(k) + " spans " +
                  fmt(preintegrations[k].dt()) + " s but its keyframes are " +
                  fmt(1e-9 * static_cast<double>(span_ns)) + " s apart");
    }
  }
}

InertialWindow make_window(const std::vector<VisualInertialKeyframe>& keyframes,
                           const std::vector<PreintegratedImu>& preintegrations,
                           const SE3& T_b_c) {
  const SE3 T_c_b = T_b_c.inverse();
  InertialWindow w;
  for (const VisualInertialKeyframe& kf : keyframes) {
    const Eigen::Matrix3d R_w_c = kf.T_w_c.rotation();
    w.R_w_b.push_back(so3_normalize(R_w_c * T_c_b.rotation()));
    w.p_vision.push_back(kf.T_w_c.translation());
    w.offset.push_back(R_w_c * T_c_b.translation());
  }
  w.preintegrations = preintegrations;
  return w;
}

void reintegrate_all(InertialWindow* w, const ImuBias& bias) {
  for (PreintegratedImu& p : w->preintegrations) p.reintegrate(bias);
}

// Gauss-Newton on the rotation residuals Log(dR(b_g)^T R_i^T R_j) over all edges, with the
// pre-integrations re-linearised at the estimate between rounds.
Eigen::Vector3d solve_gyro_bias(InertialWindow* w, const ImuBias& start) {
  ImuBias bias = start;
  for (int round = 0; round < 3; ++round) {
    reintegrate_all(w, bias);
    for (int iteration = 0; iteration < 5; ++iteration) {
      Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
      Eigen::Vector3d b = Eigen::Vector3d::Zero();
      for (size_t k = 0; k + 1 < w->R_w_b.size(); ++k) {
        const ImuState si{SE3(w->R_w_b[k], Eigen::Vector3d::Zero()), Eigen::Vector3d::Zero(), bias};
        const ImuState sj{SE3(w->R_w_b[k + 1], Eigen::Vector3d::Zero()), Eigen::Vector3d::Zero(),
                          bias};
        ImuResidualJacobians J;
        const ImuResidual r = imu_residual(w->preintegrations[k], si, sj, Eigen::Vector3d::Zero(), &J);
        const Eigen::Matrix3d Jg = J.gyro_bias_i.topRows<3>();
        H += Jg.transpose() * Jg;
        b += Jg.transpose() * r.head<3>();
      }
      const Eigen::Vector3d step = -H.ldlt().solve(b);
      if (!step.allFinite()) return Eigen::Vector3d::Constant(NAN);
      bias.b_g += step;
      if (step.norm() < 1e-12) break;
    }
  }
  reintegrate_all(w, bias);
  return bias.b_g;
}

// Std of the mean accelerations R_i dv / dt between keyframes (gravity included).
double acceleration_excitation(const InertialWindow& w) {
  std::vector<Eigen::Vector3d> a;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t k = 0; k + 1 < w.R_w_b.size(); ++k) {
    const PreintegratedImu& p = w.preintegrations[k];
    a.push_back(w.R_w_b[k] * p.delta_v() / p.dt());
    mean += a.back();
  }
  mean /= static_cast<double>(a.size());
  double var = 0.0;
  for (const Eigen::Vector3d& x : a) var += (x - mean).squaredNorm();
  return std::sqrt(var / static_cast<double>(a.size()));
}

struct LinearSolution {
  std::vector<Eigen::Vector3d> velocities;
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();
  double scale = 1.0;
  double scale_std = 0.0;
  bool rank_ok = true;
};

// Least squares for velocities, gravity and scale from
//   s (p_j - p_i) - v_i dt - g dt^2 / 2 = R_i dp - (o_j - o_i)     (divided by dt)
//   v_j - v_i - g dt = R_i dv
// With `gravity_basis` the gravity is g0 + B w (2 unknowns w), otherwise 3 free unknowns.
// Columns are normalised before the SVD; the covariance is scaled by the residual variance.
LinearSolution solve_linear(const InertialWindow& w, bool fix_scale,
                            const Eigen::Vector3d* g0, const Eigen::Matrix<double, 3, 2>* B) {
  const int n = static_cast<int>(w.R_w_b.size());
  const int g_cols = B ? 2 : 3;
  const int g_col = 3 * n, s_col = 3 * n + g_cols;
  const int cols = s_col + (fix_scale ? 0 : 1);
  const int rows = 6 * (n - 1);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows, cols);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(rows);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  for (int k = 0; k + 1 < n; ++k) {
    const PreintegratedImu& p = w.preintegrations[k];
    const double dt = p.dt();
    const Eigen::Vector3d dp_vision = (w.p_vision[k + 1] - w.p_vision[k]) / dt;
    const int r = 6 * k;
    // Position rows.
    A.block<3, 3>(r, 3 * k) = -I;
    Eigen::Vector3d rhs_p = (w.R_w_b[k] * p.delta_p() - (w.offset[k + 1] - w.offset[k])) / dt;
    if (fix_scale) rhs_p -= dp_vision; else A.block<3, 1>(r, s_col) = dp_vision;
    // Velocity rows.
    A.block<3, 3>(r + 3, 3 * k) = -I;
    A.block<3, 3>(r + 3, 3 * (k + 1)) = I;
    Eigen::Vector3d rhs_v = w.R_w_b[k] * p.delta_v();
    const Eigen::Matrix3d g_coef_p = -0.5 * dt * I, g_coef_v = -dt * I;
    if (B) {
      A.block<3, 2>(r, g_col) = g_coef_p * *B;
      A.block<3, 2>(r + 3, g_col) = g_coef_v * *B;
      rhs_p -= g_coef_p * *g0;
      rhs_v -= g_coef_v * *g0;
    } else {
      A.block<3, 3>(r, g_col) = g_coef_p;
      A.block<3, 3>(r + 3, g_col) = g_coef_v;
    }
    b.segment<3>(r) = rhs_p;
    b.segment<3>(r + 3) = rhs_v;
  }
  Eigen::VectorXd col_norm = A.colwise().norm().transpose();
  for (int c = 0; c < cols; ++c) {
    if (!(col_norm(c) > 0.0)) col_norm(c) = 1.0;
  }
  const Eigen::MatrixXd An = A * col_norm.cwiseInverse().asDiagonal();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(An, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd sv = svd.singularValues();
  LinearSolution out;
  out.rank_ok = sv(sv.size() - 1) > 1e-10 * sv(0);
  const Eigen::VectorXd xn = svd.solve(b);
  const Eigen::VectorXd x = xn.cwiseQuotient(col_norm);
  for (int k = 0; k < n; ++k) out.velocities.push_back(x.segment<3>(3 * k));
  if (B) {
    out.gravity = *g0 + *B * x.segment<2>(g_col);
  } else {
    out.gravity = x.segment<3>(g_col);
  }
  out.scale = fix_scale ? 1.0 : x(s_col);
  if (!fix_scale) {
    const double dof = std::max(1, rows - cols);
    const double sigma2 = std::max((A * x - b).squaredNorm() / dof, 1e-300);
    const Eigen::VectorXd v_row = svd.matrixV().row(s_col).transpose();
    const double var_n = v_row.cwiseQuotient(sv).squaredNorm();  // (An^T An)^-1 (s, s)
    out.scale_std = std::sqrt(sigma2 * var_n) / col_norm(s_col);
  }
  return out;
}

// Orthonormal basis of the plane orthogonal to the unit vector u.
Eigen::Matrix<double, 3, 2> tangent_basis(const Eigen::Vector3d& u) {
  const Eigen::Vector3d helper =
      std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d b1 = (helper - u * u.dot(helper)).normalized();
  Eigen::Matrix<double, 3, 2> B;
  B << b1, u.cross(b1);
  return B;
}

// Rotation taking (0, 0, -1) onto the gravity direction (no rotation about gravity).
Eigen::Matrix3d rotation_to_gravity(const Eigen::Vector3d& g_w) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(0, 0, -1), g_w.normalized())
      .toRotationMatrix();
}

InertialMapSettings map_settings(const VisualInertialInitOptions& o) {
  InertialMapSettings s;
  s.fix_scale = o.fix_scale;
  s.gravity_magnitude = o.gravity_magnitude;
  s.prior_bias = o.prior_bias;
  s.gyro_bias_prior_sigma = o.gyro_bias_prior_sigma;
  s.accel_bias_prior_sigma = o.accel_bias_prior_sigma;
  s.vision_position_sigma = o.vision_position_sigma;
  s.max_iterations = o.max_map_iterations;
  return s;
}

// The MAP from `estimate`, re-linearising the pre-integrations once when the bias moved far.
bool run_map(InertialWindow* w, const VisualInertialInitOptions& options,
             InertialMapEstimate* estimate, ImuInitResult* result) {
  const InertialMapSettings settings = map_settings(options);
  for (int round = 0; round < 2; ++round) {
    reintegrate_all(w, estimate->bias);
    const InertialMapSummary summary = solve_inertial_map(*w, settings, estimate);
    if (!summary.usable) {
      result->failure_reason = "inertial MAP failed: " + summary.message;
      return false;
    }
    if (round == 0) result->map_cost_initial = summary.initial_cost;
    result->map_cost_final = summary.final_cost;
    if (!w->preintegrations.front().needs_reintegration(estimate->bias)) break;
  }
  return true;
}

void fill_result(const InertialMapEstimate& e, double G, ImuInitResult* r) {
  r->scale = e.scale;
  r->R_w_g = e.R_w_g;
  r->gravity_w = e.R_w_g * Eigen::Vector3d(0, 0, -G);
  r->velocities = e.velocities;
  r->bias = e.bias;
}

}  // namespace

ImuInitResult initialize_visual_inertial(const std::vector<VisualInertialKeyframe>& keyframes,
                                         const std::vector<PreintegratedImu>& preintegrations,
                                         const VisualInertialInitOptions& options) {
  validate(keyframes, preintegrations, options);
  ImuInitResult result;
  const int n = static_cast<int>(keyframes.size());
  if (n < std::max(options.min_keyframes, 4)) {
    return failure(result, "need at least " + std::to_string(std::max(options.min_keyframes, 4)) +
                               " keyframes, got " + std::to_string(n));
  }
  const double duration = 1e-9 * static_cast<double>(keyframes.back().t_ns - keyframes.front().t_ns);
  if (duration < options.min_duration_s) {
    return failure(result, "keyframes span " + fmt(duration) + " s, less than " +
                               fmt(options.min_duration_s) + " s");
  }
  InertialWindow w = make_window(keyframes, preintegrations, options.T_b_c);
  const double G = options.gravity_magnitude;

  // 1. Gyroscope bias from the rotations alone.
  const Eigen::Vector3d b_g = solve_gyro_bias(&w, options.prior_bias);
  result.bias = ImuBias{b_g, options.prior_bias.b_a};
  if (!b_g.allFinite() || b_g.norm() > options.max_gyro_bias) {
    return failure(result, "gyroscope bias estimate " + fmt(b_g.norm()) +
                               " rad/s is implausible (vision rotations inconsistent with the gyro)");
  }

  // 2. Velocities, gravity and scale.
  if (!options.fix_scale) {
    const double excitation = acceleration_excitation(w);
    if (excitation < options.min_accel_excitation) {
      return failure(result, "too little acceleration excitation for the scale (" +
                                 fmt(excitation) + " m/s^2 < " +
                                 fmt(options.min_accel_excitation) + ")");
    }
  }
  LinearSolution lin = solve_linear(w, options.fix_scale, nullptr, nullptr);
  if (!lin.rank_ok) {
    return failure(result, "velocity/gravity/scale system is degenerate (too little motion)");
  }
  if (std::abs(lin.gravity.norm() - G) > options.max_gravity_magnitude_error) {
    return failure(result, "linear solve found |g| = " + fmt(lin.gravity.norm()) +
                               " m/s^2, inconsistent with " + fmt(G));
  }
  for (int iteration = 0; iteration < 4; ++iteration) {
    const Eigen::Vector3d g0 = G * lin.gravity.normalized();
    const Eigen::Matrix<double, 3, 2> B = tangent_basis(g0.normalized());
    lin = solve_linear(w, options.fix_scale, &g0, &B);
    lin.gravity = G * lin.gravity.normalized();
  }
  result.scale_linear = lin.scale;
  result.scale = lin.scale;
  result.scale_relative_std = options.fix_scale ? 0.0 : lin.scale_std / std::abs(lin.scale);
  result.velocities = lin.velocities;
  result.R_w_g = rotation_to_gravity(lin.gravity);
  result.gravity_w = lin.gravity;
  if (!options.fix_scale) {
    if (!(lin.scale > 0.0)) {
      return failure(result, "linear solve found a non-positive scale " + fmt(lin.scale));
    }
    if (result.scale_relative_std > options.max_scale_relative_std) {
      return failure(result, "scale not observable: relative std " +
                                 fmt(result.scale_relative_std) + " > " +
                                 fmt(options.max_scale_relative_std) + " (too little motion)");
    }
  }
  if (!options.refine_with_map) {
    result.success = true;
    return result;
  }

  // 3. Inertial-only MAP.
  InertialMapEstimate estimate;
  estimate.scale = lin.scale;
  estimate.R_w_g = result.R_w_g;
  estimate.velocities = lin.velocities;
  estimate.bias = result.bias;
  if (!run_map(&w, options, &estimate, &result)) return failure(result, result.failure_reason);
  const double change = estimate.scale / lin.scale - 1.0;
  fill_result(estimate, G, &result);
  if (std::abs(change) > options.max_map_scale_change) {
    return failure(result, "MAP scale " + fmt(estimate.scale) + " is inconsistent with the linear " +
                               fmt(lin.scale));
  }
  result.success = true;
  return result;
}

ImuInitResult refine_visual_inertial(const std::vector<VisualInertialKeyframe>& keyframes,
                                     const std::vector<PreintegratedImu>& preintegrations,
                                     const ImuInitResult& previous,
                                     const VisualInertialInitOptions& options) {
  validate(keyframes, preintegrations, options);
  ImuInitResult result = previous;
  result.success = false;
  result.failure_reason.clear();
  const size_t n = keyframes.size();
  if (n < 2) return failure(result, "need at least 2 keyframes to refine");
  if (!(previous.scale > 0.0) || !std::isfinite(previous.scale)) {
    throw Error("VI refinement: previous scale must be > 0");
  }
  InertialWindow w = make_window(keyframes, preintegrations, options.T_b_c);
  reintegrate_all(&w, previous.bias);
  const double G = options.gravity_magnitude;
  const Eigen::Vector3d g_w = previous.R_w_g * Eigen::Vector3d(0, 0, -G);

  InertialMapEstimate estimate;
  estimate.scale = options.fix_scale ? 1.0 : previous.scale;
  estimate.R_w_g = previous.R_w_g;
  estimate.bias = previous.bias;
  estimate.velocities.assign(previous.velocities.begin(),
                             previous.velocities.begin() +
                                 static_cast<std::ptrdiff_t>(std::min(n, previous.velocities.size())));
  if (estimate.velocities.empty()) {
    // Finite differences of the metric positions for the first keyframe.
    const Eigen::Vector3d p0 = estimate.scale * w.p_vision[0] + w.offset[0];
    const Eigen::Vector3d p1 = estimate.scale * w.p_vision[1] + w.offset[1];
    estimate.velocities.push_back((p1 - p0) / w.preintegrations[0].dt());
  }
  // Later keyframes: predicted with the IMU from the previous one.
  while (estimate.velocities.size() < n) {
    const size_t k = estimate.velocities.size() - 1;
    const PreintegratedImu& p = w.preintegrations[k];
    estimate.velocities.push_back(estimate.velocities[k] + g_w * p.dt() + w.R_w_b[k] * p.delta_v());
  }
  if (!run_map(&w, options, &estimate, &result)) return failure(result, result.failure_reason);
  fill_result(estimate, G, &result);
  if (!options.fix_scale && std::abs(estimate.scale / previous.scale - 1.0) > options.max_map_scale_change) {
    return failure(result, "refined scale " + fmt(estimate.scale) +
                               " is inconsistent with the previous " + fmt(previous.scale));
  }
  result.success = true;
  return result;
}

}  // namespace geoflow
