#include "sim/trajectory.h"

#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "common/error.h"
#include "sim/sim_random.h"
#include "sim/world.h"

namespace geoflow {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// A value and its first three derivatives with respect to one parameter.
struct Jet {
  double f = 0.0, d1 = 0.0, d2 = 0.0, d3 = 0.0;
};

// Sum of A sin(w x + phase): smooth, with exact derivatives of any order.
class Sinusoids {
 public:
  void add(double amplitude, double omega, double phase) {
    terms_.push_back({amplitude, omega, phase});
  }
  Jet eval(double x) const {
    Jet j;
    for (const Term& t : terms_) {
      const double s = std::sin(t.omega * x + t.phase), c = std::cos(t.omega * x + t.phase);
      const double w = t.omega;
      j.f += t.amplitude * s;
      j.d1 += t.amplitude * w * c;
      j.d2 -= t.amplitude * w * w * s;
      j.d3 -= t.amplitude * w * w * w * c;
    }
    return j;
  }
  // Largest possible |value| (sum of amplitudes).
  double bound() const {
    double b = 0.0;
    for (const Term& t : terms_) b += std::abs(t.amplitude);
    return b;
  }

 private:
  struct Term {
    double amplitude, omega, phase;
  };
  std::vector<Term> terms_;
};

// Heading atan2(y', x') of a planar curve and its first two derivatives, from the curve's first
// three derivatives (exact: d/dx atan2 = (x' y'' - y' x'') / |c'|^2, differentiated once more).
Jet heading_of(const Jet& x, const Jet& y) {
  const double n2 = x.d1 * x.d1 + y.d1 * y.d1;
  const double cross = x.d1 * y.d2 - y.d1 * x.d2;
  const double cross_dot = x.d1 * y.d3 - y.d1 * x.d3;  // d/dx of cross
  const double n2_dot = 2.0 * (x.d1 * x.d2 + y.d1 * y.d2);
  Jet h;
  h.f = std::atan2(y.d1, x.d1);
  h.d1 = cross / n2;
  h.d2 = (cross_dot * n2 - cross * n2_dot) / (n2 * n2);
  return h;
}

// tau(t): the motion clock. Identity for aggressive motion; for handheld motion it stays at 0
// for the static start and then accelerates to rate 1 with tau' = smootherstep, so tau' and
// tau'' are continuous (position C2 and more: C3, since smootherstep has zero slope at its ends).
class TimeWarp {
 public:
  TimeWarp(double static_s, double blend_s) : static_s_(static_s), blend_s_(blend_s) {}
  // Returns tau, tau' and tau'' (in f, d1, d2).
  Jet eval(double t) const {
    Jet j;
    if (blend_s_ <= 0.0) {
      j.f = t - static_s_;
      j.d1 = 1.0;
      return j;
    }
    const double u = t - static_s_;
    if (u <= 0.0) return j;  // exactly static
    if (u >= blend_s_) {
      j.f = 0.5 * blend_s_ + (u - blend_s_);
      j.d1 = 1.0;
      return j;
    }
    const double x = u / blend_s_, x2 = x * x, x3 = x2 * x;
    j.f = blend_s_ * x3 * x * (x2 - 3.0 * x + 2.5);         // D * integral of smootherstep
    j.d1 = x3 * (6.0 * x2 - 15.0 * x + 10.0);               // smootherstep
    j.d2 = 30.0 * x2 * (x - 1.0) * (x - 1.0) / blend_s_;    // its derivative / D
    return j;
  }
  double static_s() const { return static_s_; }

 private:
  double static_s_, blend_s_;
};

// Position, base heading and Euler wobble as functions of the motion clock tau.
class PathModel {
 public:
  virtual ~PathModel() = default;
  // Position and its first two tau-derivatives per axis.
  virtual void position(double tau, Jet* x, Jet* y, Jet* z) const = 0;
  // Yaw along the path (direction the body should face), with two tau-derivatives.
  virtual Jet base_yaw(double tau) const = 0;
};

struct EulerWobble {
  Sinusoids roll, pitch, yaw;
  double pitch_offset = 0.0;
};

class EulerPathTrajectory : public SimTrajectory {
 public:
  EulerPathTrajectory(std::unique_ptr<PathModel> path, EulerWobble wobble, TimeWarp warp,
                      int64_t start_ns, int64_t end_ns)
      : path_(std::move(path)), wobble_(std::move(wobble)), warp_(warp), start_ns_(start_ns),
        end_ns_(end_ns) {}

  int64_t start_ns() const override { return start_ns_; }
  int64_t end_ns() const override { return end_ns_; }

  BodyState at(int64_t t_ns) const override {
    const double t = 1e-9 * static_cast<double>(t_ns - start_ns_);
    const Jet tau = warp_.eval(t);
    // d/dt of a tau-function g: g' tau'; second derivative: g'' tau'^2 + g' tau''.
    auto chain = [&tau](const Jet& g) {
      Jet out;
      out.f = g.f;
      out.d1 = g.d1 * tau.d1;
      out.d2 = g.d2 * tau.d1 * tau.d1 + g.d1 * tau.d2;
      return out;
    };
    Jet x, y, z;
    path_->position(tau.f, &x, &y, &z);
    x = chain(x);
    y = chain(y);
    z = chain(z);
    Jet yaw = path_->base_yaw(tau.f);
    const Jet yaw_wobble = wobble_.yaw.eval(tau.f);
    yaw.f += yaw_wobble.f;
    yaw.d1 += yaw_wobble.d1;
    yaw.d2 += yaw_wobble.d2;
    yaw = chain(yaw);
    Jet pitch = chain(wobble_.pitch.eval(tau.f));
    pitch.f += wobble_.pitch_offset;
    const Jet roll = chain(wobble_.roll.eval(tau.f));

    BodyState s;
    s.t_ns = t_ns;
    // R = Rz(yaw) Ry(pitch) Rx(roll).
    const Eigen::Matrix3d R =
        (Eigen::AngleAxisd(yaw.f, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(pitch.f, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(roll.f, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    s.T_w_b = SE3(R, Eigen::Vector3d(x.f, y.f, z.f));
    s.v_w = Eigen::Vector3d(x.d1, y.d1, z.d1);
    s.a_w = Eigen::Vector3d(x.d2, y.d2, z.d2);

    // omega_b = Rx^T Ry^T (0,0,yaw') + Rx^T (0,pitch',0) + (roll',0,0), and its time derivative.
    const double sr = std::sin(roll.f), cr = std::cos(roll.f);
    const double sp = std::sin(pitch.f), cp = std::cos(pitch.f);
    const double r1 = roll.d1, p1 = pitch.d1, y1 = yaw.d1;
    const double r2 = roll.d2, p2 = pitch.d2, y2 = yaw.d2;
    s.omega_b = Eigen::Vector3d(r1 - y1 * sp, p1 * cr + y1 * cp * sr, -p1 * sr + y1 * cp * cr);
    s.alpha_b = Eigen::Vector3d(
        r2 - y2 * sp - y1 * p1 * cp,
        p2 * cr - p1 * r1 * sr + y2 * cp * sr - y1 * p1 * sp * sr + y1 * r1 * cp * cr,
        -p2 * sr - p1 * r1 * cr + y2 * cp * cr - y1 * p1 * sp * cr - y1 * r1 * cp * sr);
    return s;
  }

 private:
  std::unique_ptr<PathModel> path_;
  EulerWobble wobble_;
  TimeWarp warp_;
  int64_t start_ns_, end_ns_;
};

// Room: an ellipse around the room centre traversed at constant angular rate, plus sinusoids.
class RoomPath : public PathModel {
 public:
  RoomPath(double ax, double ay, double z0, double theta0, double rate, Sinusoids dx,
           Sinusoids dy, Sinusoids dz)
      : ax_(ax), ay_(ay), z0_(z0), theta0_(theta0), rate_(rate), dx_(std::move(dx)),
        dy_(std::move(dy)), dz_(std::move(dz)) {}

  void position(double tau, Jet* x, Jet* y, Jet* z) const override {
    const Jet ex = ellipse_x(tau), ey = ellipse_y(tau);
    const Jet wx = dx_.eval(tau), wy = dy_.eval(tau), wz = dz_.eval(tau);
    *x = {ex.f + wx.f, ex.d1 + wx.d1, ex.d2 + wx.d2, 0.0};
    *y = {ey.f + wy.f, ey.d1 + wy.d1, ey.d2 + wy.d2, 0.0};
    *z = {z0_ + wz.f, wz.d1, wz.d2, 0.0};
  }
  Jet base_yaw(double tau) const override { return heading_of(ellipse_x(tau), ellipse_y(tau)); }

 private:
  Jet ellipse_x(double tau) const {
    const double th = theta0_ + rate_ * tau, w = rate_;
    const double c = std::cos(th), s = std::sin(th);
    return {ax_ * c, -ax_ * w * s, -ax_ * w * w * c, ax_ * w * w * w * s};
  }
  Jet ellipse_y(double tau) const {
    const double th = theta0_ + rate_ * tau, w = rate_;
    const double c = std::cos(th), s = std::sin(th);
    return {ay_ * s, ay_ * w * c, -ay_ * w * w * s, -ay_ * w * w * w * c};
  }

  double ax_, ay_, z0_, theta0_, rate_;
  Sinusoids dx_, dy_, dz_;
};

// The corridor centreline (a rounded rectangle with the corridor's half-width as corner radius)
// as a smoothed Fourier series in arc length: position and heading then have exact derivatives
// of every order and the corners have no curvature jumps (a line-arc path would make the
// accelerometer jump). The series does not depend on any seed, so it is fitted once.
struct CentrelineSeries {
  static constexpr int kHarmonics = 64;
  double length = 0.0;
  Eigen::Vector2d cos_coeff[kHarmonics + 1];
  Eigen::Vector2d sin_coeff[kHarmonics + 1];
};

// Arc-length point on the rounded rectangle |x| = hx, |y| = hy with corner radius r, starting
// at (0, -hy) going counter-clockwise; s in [0, length].
Eigen::Vector2d rounded_rectangle(double hx, double hy, double r, double s) {
  const double straight_x = 2.0 * (hx - r), straight_y = 2.0 * (hy - r), arc = 0.5 * kPi * r;
  const double half_x = 0.5 * straight_x;
  struct Piece {
    double len;
    bool is_arc;
    Eigen::Vector2d start_or_centre, direction;
    double angle0;
  };
  // Start in the middle of the bottom side; the nine pieces in order.
  const Piece pieces[9] = {
      {half_x, false, {0.0, -hy}, {1.0, 0.0}, 0.0},
      {arc, true, {hx - r, -hy + r}, {0, 0}, -0.5 * kPi},
      {straight_y, false, {hx, -hy + r}, {0.0, 1.0}, 0.0},
      {arc, true, {hx - r, hy - r}, {0, 0}, 0.0},
      {straight_x, false, {hx - r, hy}, {-1.0, 0.0}, 0.0},
      {arc, true, {-hx + r, hy - r}, {0, 0}, 0.5 * kPi},
      {straight_y, false, {-hx, hy - r}, {0.0, -1.0}, 0.0},
      {arc, true, {-hx + r, -hy + r}, {0, 0}, kPi},
      {half_x, false, {-hx + r, -hy}, {1.0, 0.0}, 0.0},
  };
  for (const Piece& p : pieces) {
    if (s <= p.len) {
      if (!p.is_arc) return p.start_or_centre + s * p.direction;
      const double angle = p.angle0 + s / r;
      return p.start_or_centre + r * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    }
    s -= p.len;
  }
  return Eigen::Vector2d(0.0, -hy);
}

CentrelineSeries fit_corridor_centreline() {
  const double hx = kCorridorOuterHalfX - 0.5 * kCorridorWidth;
  const double hy = kCorridorOuterHalfY - 0.5 * kCorridorWidth;
  const double r = 0.5 * kCorridorWidth;
  CentrelineSeries series;
  series.length = 4.0 * (hx - r) + 4.0 * (hy - r) + 2.0 * kPi * r;
  const int samples = 8192;
  std::vector<Eigen::Vector2d> pts(samples);
  for (int i = 0; i < samples; ++i) pts[i] = rounded_rectangle(hx, hy, r, series.length * i / samples);
  // Gaussian damping of the harmonics rounds the corners over ~L / (2 pi k0) = 0.6 m.
  const double k0 = 20.0;
  for (int k = 0; k <= CentrelineSeries::kHarmonics; ++k) {
    Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();
    for (int i = 0; i < samples; ++i) {
      const double phase = 2.0 * kPi * k * i / samples;
      a += pts[i] * std::cos(phase);
      b += pts[i] * std::sin(phase);
    }
    const double norm = (k == 0 ? 1.0 : 2.0) / samples;
    const double damp = std::exp(-0.5 * (k / k0) * (k / k0));
    series.cos_coeff[k] = a * norm * damp;
    series.sin_coeff[k] = b * norm * damp;
  }
  return series;
}

// Immutable after its thread-safe first initialisation.
const CentrelineSeries& corridor_centreline() {
  static const CentrelineSeries series = fit_corridor_centreline();
  return series;
}

// Corridor loop: the centreline traversed at a constant parameter rate, plus sinusoids.
class CorridorPath : public PathModel {
 public:
  CorridorPath(double speed_scale, double direction, Sinusoids dx, Sinusoids dy, Sinusoids dz,
               double z0)
      : series_(corridor_centreline()), speed_scale_(speed_scale), direction_(direction),
        dx_(std::move(dx)), dy_(std::move(dy)), dz_(std::move(dz)), z0_(z0) {}

  static double loop_length() { return corridor_centreline().length; }

  void position(double tau, Jet* x, Jet* y, Jet* z) const override {
    Jet cx, cy;
    centreline(tau, &cx, &cy);
    const Jet wx = dx_.eval(tau), wy = dy_.eval(tau), wz = dz_.eval(tau);
    *x = {cx.f + wx.f, cx.d1 + wx.d1, cx.d2 + wx.d2, 0.0};
    *y = {cy.f + wy.f, cy.d1 + wy.d1, cy.d2 + wy.d2, 0.0};
    *z = {z0_ + wz.f, wz.d1, wz.d2, 0.0};
  }
  Jet base_yaw(double tau) const override {
    Jet cx, cy;
    centreline(tau, &cx, &cy);
    return heading_of(cx, cy);
  }

 private:
  // Centreline at arc length direction * speed_scale * tau, derivatives w.r.t. tau.
  void centreline(double tau, Jet* x, Jet* y) const {
    const double rate = direction_ * speed_scale_ * 2.0 * kPi / series_.length;  // d sigma/d tau
    const double sigma = rate * tau;
    *x = Jet{series_.cos_coeff[0].x(), 0, 0, 0};
    *y = Jet{series_.cos_coeff[0].y(), 0, 0, 0};
    for (int k = 1; k <= CentrelineSeries::kHarmonics; ++k) {
      const double c = std::cos(k * sigma), s = std::sin(k * sigma);
      const double kr = k * rate, kr2 = kr * kr, kr3 = kr2 * kr;
      const Eigen::Vector2d& A = series_.cos_coeff[k];
      const Eigen::Vector2d& B = series_.sin_coeff[k];
      const Eigen::Vector2d f = A * c + B * s;
      const Eigen::Vector2d g = -A * s + B * c;  // d f / d(k sigma)
      x->f += f.x();
      x->d1 += kr * g.x();
      x->d2 -= kr2 * f.x();
      x->d3 -= kr3 * g.x();
      y->f += f.y();
      y->d1 += kr * g.y();
      y->d2 -= kr2 * f.y();
      y->d3 -= kr3 * g.y();
    }
  }

  const CentrelineSeries& series_;
  double speed_scale_, direction_;
  Sinusoids dx_, dy_, dz_;
  double z0_;
};

// Hovering near a point: position = centre + sinusoids, base yaw sweeping at a constant rate.
class HoverPath : public PathModel {
 public:
  HoverPath(Eigen::Vector3d centre, double yaw0, double yaw_rate, Sinusoids dx, Sinusoids dy, Sinusoids dz)
      : centre_(std::move(centre)), yaw0_(yaw0), yaw_rate_(yaw_rate), dx_(std::move(dx)), dy_(std::move(dy)),
        dz_(std::move(dz)) {}
  void position(double tau, Jet* x, Jet* y, Jet* z) const override {
    const Jet wx = dx_.eval(tau), wy = dy_.eval(tau), wz = dz_.eval(tau);
    *x = {centre_.x() + wx.f, wx.d1, wx.d2, 0.0};
    *y = {centre_.y() + wy.f, wy.d1, wy.d2, 0.0};
    *z = {centre_.z() + wz.f, wz.d1, wz.d2, 0.0};
  }
  Jet base_yaw(double tau) const override { return {yaw0_ + yaw_rate_ * tau, yaw_rate_, 0.0, 0.0}; }

 private:
  Eigen::Vector3d centre_;
  double yaw0_, yaw_rate_;
  Sinusoids dx_, dy_, dz_;
};

// Along the street centreline y = A sin(k x) at a constant rate along x, plus a lane wobble.
class StreetPath : public PathModel {
 public:
  StreetPath(double speed, Sinusoids lane, Sinusoids dz) : speed_(speed), lane_(std::move(lane)), dz_(std::move(dz)) {}
  void position(double tau, Jet* x, Jet* y, Jet* z) const override {
    *x = {speed_ * tau, speed_, 0.0, 0.0};
    const Jet road = road_y(tau), lane = lane_.eval(tau), wz = dz_.eval(tau);
    *y = {road.f + lane.f, road.d1 + lane.d1, road.d2 + lane.d2, road.d3 + lane.d3};
    *z = {kCameraHeight + wz.f, wz.d1, wz.d2, 0.0};
  }
  Jet base_yaw(double tau) const override {
    const Jet x{speed_ * tau, speed_, 0.0, 0.0};
    const Jet road = road_y(tau), lane = lane_.eval(tau);
    return heading_of(x, Jet{road.f + lane.f, road.d1 + lane.d1, road.d2 + lane.d2, road.d3 + lane.d3});
  }

 private:
  static constexpr double kCameraHeight = 1.65;  // KITTI's cameras
  Jet road_y(double tau) const {
    const double k = 2.0 * kPi / kStreetWavelength, w = k * speed_, a = kStreetAmplitude;
    const double s = std::sin(w * tau), c = std::cos(w * tau);
    return {a * s, a * w * c, -a * w * w * s, -a * w * w * w * c};
  }
  double speed_;
  Sinusoids lane_, dz_;
};

void check_seconds(double seconds, const char* who) {
  if (!(seconds > 0.0) || !std::isfinite(seconds) || seconds > 1e6) {
    throw Error(std::string(who) + ": seconds must be in (0, 1e6], got " +
                std::to_string(seconds));
  }
}

int64_t end_time(int64_t start_ns, double seconds) {
  return start_ns + static_cast<int64_t>(std::llround(seconds * 1e9));
}

// Sum of `count` sinusoids with amplitudes in [a_lo, a_hi] (total scaled to at most `bound`),
// frequencies in [w_lo, w_hi] rad/s and random phases.
Sinusoids random_sinusoids(std::mt19937_64& rng, int count, double a_lo, double a_hi,
                           double w_lo, double w_hi, double bound) {
  std::vector<double> amplitudes(count), omegas(count), phases(count);
  double total = 0.0;
  for (int i = 0; i < count; ++i) {
    amplitudes[i] = uniform(rng, a_lo, a_hi);
    omegas[i] = uniform(rng, w_lo, w_hi);
    phases[i] = uniform(rng, 0.0, 2.0 * kPi);
    total += amplitudes[i];
  }
  const double scale = total > bound ? bound / total : 1.0;
  Sinusoids out;
  for (int i = 0; i < count; ++i) out.add(amplitudes[i] * scale, omegas[i], phases[i]);
  return out;
}

EulerWobble random_wobble(std::mt19937_64& rng, MotionStyle style) {
  EulerWobble w;
  if (style == MotionStyle::kHandheld) {
    w.yaw = random_sinusoids(rng, 2, 4 * kDeg, 8 * kDeg, 0.3, 0.9, 12 * kDeg);
    w.pitch = random_sinusoids(rng, 2, 1.5 * kDeg, 3 * kDeg, 0.4, 1.2, 5 * kDeg);
    w.roll = random_sinusoids(rng, 2, 1 * kDeg, 2 * kDeg, 0.4, 1.5, 3 * kDeg);
    w.pitch_offset = uniform(rng, 0.0, 5.0) * kDeg;  // slightly nose-down
  } else {
    w.yaw = random_sinusoids(rng, 2, 10 * kDeg, 15 * kDeg, 1.0, 2.5, 25 * kDeg);
    w.pitch = random_sinusoids(rng, 2, 5 * kDeg, 8 * kDeg, 1.2, 3.0, 15 * kDeg);
    w.roll = random_sinusoids(rng, 2, 5 * kDeg, 8 * kDeg, 1.2, 3.0, 15 * kDeg);
    w.pitch_offset = uniform(rng, -3.0, 3.0) * kDeg;
  }
  return w;
}

TimeWarp warp_for(MotionStyle style) {
  return style == MotionStyle::kHandheld ? TimeWarp(kHandheldStaticSeconds, kHandheldBlendSeconds)
                                         : TimeWarp(0.0, 0.0);
}

// Perimeter of an ellipse (Ramanujan).
double ellipse_perimeter(double a, double b) {
  return kPi * (3.0 * (a + b) - std::sqrt((3.0 * a + b) * (a + 3.0 * b)));
}

}  // namespace

std::unique_ptr<SimTrajectory> make_room_trajectory(MotionStyle style, double seconds,
                                                    uint64_t seed, int64_t start_ns) {
  check_seconds(seconds, "make_room_trajectory");
  std::mt19937_64 rng(derive_seed(seed, 0x500Du));
  const bool handheld = style == MotionStyle::kHandheld;
  const double ax = uniform(rng, 1.6, 2.0), ay = uniform(rng, 0.9, 1.2);
  const double speed = handheld ? uniform(rng, 0.6, 0.85) : uniform(rng, 1.7, 2.1);
  const double direction = uniform01(rng) < 0.5 ? 1.0 : -1.0;
  const double rate = direction * speed * 2.0 * kPi / ellipse_perimeter(ax, ay);
  const double theta0 = uniform(rng, 0.0, 2.0 * kPi);
  // The wobble bounds keep |x| <= 2.5, |y| <= 1.6, z in [1.2, 1.9]: >= 1.4 m from the walls.
  Sinusoids dx, dy, dz;
  const double z0 = 1.55;
  if (handheld) {
    dx = random_sinusoids(rng, 2, 0.05, 0.15, 0.3, 1.2, 0.3);
    dy = random_sinusoids(rng, 2, 0.05, 0.15, 0.3, 1.2, 0.3);
    dz = random_sinusoids(rng, 2, 0.03, 0.08, 0.3, 1.0, 0.15);
    dz.add(uniform(rng, 0.008, 0.015), 2.0 * kPi * uniform(rng, 1.6, 2.0),
           uniform(rng, 0.0, 2.0 * kPi));  // walking bob
  } else {
    dx = random_sinusoids(rng, 2, 0.1, 0.2, 1.5, 3.0, 0.4);
    dy = random_sinusoids(rng, 2, 0.1, 0.2, 1.5, 3.0, 0.4);
    dz = random_sinusoids(rng, 2, 0.08, 0.15, 1.0, 3.0, 0.3);
  }
  EulerWobble wobble = random_wobble(rng, style);
  auto path = std::make_unique<RoomPath>(ax, ay, z0, theta0, rate, std::move(dx), std::move(dy),
                                         std::move(dz));
  return std::make_unique<EulerPathTrajectory>(std::move(path), std::move(wobble),
                                               warp_for(style), start_ns,
                                               end_time(start_ns, seconds));
}

std::unique_ptr<SimTrajectory> make_corridor_loop_trajectory(MotionStyle style, double seconds,
                                                             uint64_t seed, int64_t start_ns, double lap_seconds) {
  check_seconds(seconds, "make_corridor_loop_trajectory");
  if (!(lap_seconds <= seconds)) {
    throw Error("make_corridor_loop_trajectory: the lap of " + std::to_string(lap_seconds) +
                " s is longer than the sequence of " + std::to_string(seconds) + " s");
  }
  const TimeWarp warp = warp_for(style);
  const double tau_end = warp.eval(lap_seconds > 0.0 ? lap_seconds : seconds).f;
  if (!(tau_end > 0.0)) {
    throw Error("make_corridor_loop_trajectory: seconds must exceed the static start of " +
                std::to_string(kHandheldStaticSeconds) + " s for handheld motion");
  }
  std::mt19937_64 rng(derive_seed(seed, 0xC022u));
  const bool handheld = style == MotionStyle::kHandheld;
  const double direction = uniform01(rng) < 0.5 ? 1.0 : -1.0;
  Sinusoids dx, dy, dz;
  if (handheld) {
    dx = random_sinusoids(rng, 2, 0.03, 0.08, 0.3, 1.2, 0.12);
    dy = random_sinusoids(rng, 2, 0.03, 0.08, 0.3, 1.2, 0.12);
    dz = random_sinusoids(rng, 2, 0.03, 0.06, 0.3, 1.0, 0.1);
    dz.add(uniform(rng, 0.008, 0.015), 2.0 * kPi * uniform(rng, 1.6, 2.0),
           uniform(rng, 0.0, 2.0 * kPi));
  } else {
    dx = random_sinusoids(rng, 2, 0.08, 0.15, 1.5, 3.0, 0.25);
    dy = random_sinusoids(rng, 2, 0.08, 0.15, 1.5, 3.0, 0.25);
    dz = random_sinusoids(rng, 2, 0.05, 0.12, 1.0, 3.0, 0.2);
  }
  EulerWobble wobble = random_wobble(rng, style);
  // Scale the speed so that one loop takes tau_end of the motion clock.
  auto path = std::make_unique<CorridorPath>(CorridorPath::loop_length() / tau_end, direction,
                                             std::move(dx), std::move(dy), std::move(dz), 1.5);
  return std::make_unique<EulerPathTrajectory>(std::move(path), std::move(wobble), warp, start_ns,
                                               end_time(start_ns, seconds));
}

std::unique_ptr<SimTrajectory> make_room_rpy_trajectory(double seconds, uint64_t seed, int64_t start_ns) {
  check_seconds(seconds, "make_room_rpy_trajectory");
  std::mt19937_64 rng(derive_seed(seed, 0x52F1u));
  const Eigen::Vector3d centre(uniform(rng, -0.8, 0.8), uniform(rng, -0.5, 0.5), 1.55);
  Sinusoids dx = random_sinusoids(rng, 2, 0.05, 0.1, 0.4, 1.2, 0.2);
  Sinusoids dy = random_sinusoids(rng, 2, 0.05, 0.1, 0.4, 1.2, 0.2);
  Sinusoids dz = random_sinusoids(rng, 2, 0.03, 0.06, 0.4, 1.2, 0.1);
  const double sweep = (uniform01(rng) < 0.5 ? 1.0 : -1.0) * uniform(rng, 12.0, 18.0) * kDeg;
  EulerWobble wobble;
  wobble.yaw = random_sinusoids(rng, 2, 12 * kDeg, 18 * kDeg, 2.2, 2.8, 30 * kDeg);
  wobble.pitch = random_sinusoids(rng, 2, 6 * kDeg, 9 * kDeg, 2.5, 3.2, 15 * kDeg);
  wobble.roll = random_sinusoids(rng, 2, 6 * kDeg, 9 * kDeg, 2.5, 3.2, 15 * kDeg);
  auto path = std::make_unique<HoverPath>(centre, uniform(rng, -kPi, kPi), sweep, std::move(dx), std::move(dy),
                                          std::move(dz));
  return std::make_unique<EulerPathTrajectory>(std::move(path), std::move(wobble), TimeWarp(0.5, 1.0), start_ns,
                                               end_time(start_ns, seconds));
}

std::unique_ptr<SimTrajectory> make_street_trajectory(double seconds, uint64_t seed, int64_t start_ns,
                                                      double speed_mps) {
  check_seconds(seconds, "make_street_trajectory");
  if (!(speed_mps > 0.0) || !(speed_mps < 100.0)) throw Error("make_street_trajectory: speed must be in (0, 100) m/s");
  std::mt19937_64 rng(derive_seed(seed, 0x57E1u));
  Sinusoids lane = random_sinusoids(rng, 2, 0.1, 0.25, 0.1, 0.3, 0.4);
  Sinusoids dz = random_sinusoids(rng, 2, 0.005, 0.01, 4.0, 9.0, 0.02);
  EulerWobble wobble;
  wobble.yaw = random_sinusoids(rng, 1, 0.1 * kDeg, 0.3 * kDeg, 0.5, 1.5, 0.3 * kDeg);
  wobble.pitch = random_sinusoids(rng, 2, 0.2 * kDeg, 0.3 * kDeg, 3.0, 8.0, 0.6 * kDeg);
  wobble.roll = random_sinusoids(rng, 2, 0.2 * kDeg, 0.3 * kDeg, 2.0, 6.0, 0.6 * kDeg);
  auto path = std::make_unique<StreetPath>(speed_mps, std::move(lane), std::move(dz));
  return std::make_unique<EulerPathTrajectory>(std::move(path), std::move(wobble), TimeWarp(0.0, 0.0), start_ns,
                                               end_time(start_ns, seconds));
}

}  // namespace geoflow
