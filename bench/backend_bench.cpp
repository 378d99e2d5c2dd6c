// Back-end timings on the feature-level simulator's 3-fisheye scenario: motion-only BA of one
// frame (visual, and with the IMU to the previous keyframe) and local visual-inertial BA over a
// 10-keyframe window, from perturbed initial values (10 cm / 5 deg, zero biases).
#include <benchmark/benchmark.h>

#include <random>

#include "backend/ba_scenario.h"
#include "backend/bundle_adjustment.h"
#include "backend/motion_only_ba.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

// ~170 observations per camera and keyframe with 300 landmarks in the room.
test::BaScenarioOptions bench_scenario_options() {
  test::BaScenarioOptions o;
  o.seed = 11;
  o.num_landmarks = 300;
  o.outlier_fraction = 0.05;
  return o;
}

const test::BaScenario& bench_scenario() {
  static const test::BaScenario scenario = test::make_ba_scenario(bench_scenario_options());
  return scenario;
}

MotionOnlyBaProblem motion_problem(const test::BaScenario& sc, int k, bool with_imu) {
  std::mt19937_64 rng(k);
  MotionOnlyBaProblem p;
  p.rig = sc.problem.rig;
  p.frame = sc.truth[k];
  p.frame.T_w_b =
      SE3(p.frame.T_w_b.rotation() * so3_exp(5.0 * M_PI / 180.0 * test::random_unit(rng)),
          p.frame.T_w_b.translation() + 0.10 * test::random_unit(rng));
  p.frame.bias = ImuBias();
  for (const BaObservation& ob : sc.problem.observations) {
    if (ob.keyframe != k) continue;
    MotionOnlyObservation m;
    m.camera = ob.camera;
    m.P_w = sc.true_points[ob.point];
    m.uv = ob.uv;
    m.octave = ob.octave;
    p.observations.push_back(m);
  }
  if (with_imu) {
    for (const BaImuEdge& e : sc.problem.imu_edges) {
      if (e.to == k) {
        p.previous = sc.truth[e.from];
        p.imu = e.preintegration;
      }
    }
  }
  return p;
}

void BM_MotionOnlyBa(benchmark::State& state) {
  const test::BaScenario& sc = bench_scenario();
  const bool with_imu = state.range(0) != 0;
  const MotionOnlyBaProblem initial = motion_problem(sc, 8, with_imu);
  BaOptions o;
  o.rounds = 4;  // ORB-SLAM3's tracking schedule: 4 rounds of 10 iterations
  o.max_iterations = 10;
  int iterations = 0;
  for (auto _ : state) {
    state.PauseTiming();
    MotionOnlyBaProblem p = initial;
    state.ResumeTiming();
    const MotionOnlyBaReport r = motion_only_bundle_adjustment(&p, o);
    iterations = r.iterations;
    benchmark::DoNotOptimize(p.frame.T_w_b);
  }
  state.counters["observations"] = static_cast<double>(initial.observations.size());
  state.counters["lm_iterations"] = iterations;
}
BENCHMARK(BM_MotionOnlyBa)->Arg(0)->Arg(1)->ArgNames({"imu"})->Unit(benchmark::kMillisecond);

void BM_LocalBa(benchmark::State& state) {
  const test::BaScenario& sc = bench_scenario();
  BaOptions o;
  o.rounds = 2;
  o.max_iterations = 10;
  o.max_solver_time_s = 10.0;
  o.linear_solver =
      state.range(0) == 0 ? BaLinearSolver::kDenseSchur : BaLinearSolver::kSparseSchur;
  BaReport r;
  for (auto _ : state) {
    state.PauseTiming();
    BaProblem p = sc.problem;
    state.ResumeTiming();
    r = local_bundle_adjustment(&p, 10, o);
    benchmark::DoNotOptimize(p.keyframes.back().T_w_b);
  }
  state.counters["keyframes"] = r.num_free_keyframes;
  state.counters["points"] = r.num_free_points;
  state.counters["observations"] = r.num_used;
  state.counters["obs_per_camera"] =
      double(r.num_used) / (3.0 * (r.num_free_keyframes + r.num_fixed_keyframes));
  state.counters["lm_iterations"] = r.iterations;
}
BENCHMARK(BM_LocalBa)->Arg(0)->Arg(1)->ArgNames({"sparse"})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace geoflow

BENCHMARK_MAIN();
