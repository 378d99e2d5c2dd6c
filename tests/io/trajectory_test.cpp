#include "io/trajectory.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <unistd.h>

#include "common/error.h"
#include "geometry/so3.h"

namespace geoflow {
namespace {

class TrajectoryFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           (std::string("geoflow_traj_") + info->name() + "_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string write_file(const std::string& name, const std::string& content) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << content;
    return path;
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Expects an InputError naming the file and (when line > 0) the line, with `fragment` in it.
  void expect_input_error(const std::string& file, int line, const std::string& fragment,
                          Trajectory (*reader)(const std::string&) = &read_trajectory) {
    try {
      reader(file);
      FAIL() << "no exception for " << file;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  }

  std::filesystem::path dir_;
};

Trajectory random_trajectory(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Trajectory out;
  int64_t t = 1403636579763555584LL;  // a real EuRoC timestamp: ns digits beyond double precision
  for (int i = 0; i < n; ++i) {
    t += 5000000 + (i % 7) * 13;  // irregular ns steps
    out.push_back({t, SE3(so3_exp(Eigen::Vector3d(g(rng), g(rng), g(rng))),
                          Eigen::Vector3d(10 * g(rng), 10 * g(rng), g(rng)))});
  }
  return out;
}

void expect_same_poses(const Trajectory& a, const Trajectory& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t_ns, b[i].t_ns) << i;
    EXPECT_LT((a[i].T_w_b.matrix() - b[i].T_w_b.matrix()).norm(), 4e-15) << i;  // a few ulps: clang and gcc round the quaternion apart
  }
}

TEST_F(TrajectoryFileTest, TumRoundTripKeepsNanosecondsExactly) {
  const Trajectory traj = random_trajectory(100, 1);
  const std::string file = path("traj.txt");
  write_tum_trajectory(file, traj);
  expect_same_poses(read_tum_trajectory(file), traj);
  expect_same_poses(read_trajectory(file), traj);
}

TEST_F(TrajectoryFileTest, TumWritesSecondsWithNineDecimalsAndXyzwOrder) {
  const SE3 T(Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5), Eigen::Vector3d(1.5, -2.0, 0.25));
  const std::string file = path("one.txt");
  write_tum_trajectory(file, {{1305031102175304000LL, T}, {1305031102175304001LL, T}});
  std::ifstream in(file);
  std::string header, line1, line2;
  std::getline(in, header);
  std::getline(in, line1);
  std::getline(in, line2);
  EXPECT_EQ(header[0], '#');
  EXPECT_EQ(line1, "1305031102.175304000 1.5 -2 0.25 0.5 -0.5 0.5 0.5");
  EXPECT_EQ(line2.substr(0, 21), "1305031102.175304001 ");
}

TEST_F(TrajectoryFileTest, TumReadsKnownValuesCommentsAndBlankLines) {
  const std::string file = write_file("gt.txt",
                                      "# ground truth trajectory\n"
                                      "# timestamp tx ty tz qx qy qz qw\n"
                                      "\n"
                                      "1305031098.6659 1.3563 0.6305 1.6380 0.6132 0.5962 -0.3311 -0.3986\r\n"
                                      "1305031098.6758\t1.3543 0.6306 1.6360 0.6129 0.5966 -0.3316 -0.3980\n");
  const Trajectory t = read_tum_trajectory(file);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].t_ns, 1305031098665900000LL);
  EXPECT_EQ(t[1].t_ns, 1305031098675800000LL);
  EXPECT_NEAR(t[0].T_w_b.translation().x(), 1.3563, 1e-15);
  EXPECT_NEAR(t[0].T_w_b.translation().z(), 1.6380, 1e-15);
  // Quaternion read as x y z w (then normalised).
  const Eigen::Quaterniond q = t[0].T_w_b.quaternion();
  const Eigen::Quaterniond expected = Eigen::Quaterniond(-0.3986, 0.6132, 0.5962, -0.3311).normalized();
  EXPECT_LT(q.angularDistance(expected), 1e-12);
}

TEST_F(TrajectoryFileTest, EurocRoundTripWithVelocityAndBiases) {
  std::vector<GroundTruthState> states;
  std::mt19937_64 rng(2);
  std::normal_distribution<double> g(0.0, 1.0);
  for (const StampedPose& p : random_trajectory(50, 3)) {
    GroundTruthState s;
    s.t_ns = p.t_ns;
    s.T_w_b = p.T_w_b;
    s.v_w = Eigen::Vector3d(g(rng), g(rng), g(rng));
    s.b_g = 1e-3 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    s.b_a = 1e-2 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    states.push_back(s);
  }
  const std::string file = path("data.csv");
  write_euroc_groundtruth(file, states);
  const auto back = read_euroc_groundtruth(file);
  ASSERT_EQ(back.size(), states.size());
  for (std::size_t i = 0; i < states.size(); ++i) {
    EXPECT_EQ(back[i].t_ns, states[i].t_ns);
    EXPECT_LT((back[i].T_w_b.matrix() - states[i].T_w_b.matrix()).norm(), 1e-15);
    EXPECT_EQ(back[i].v_w, states[i].v_w);  // shortest round-trip doubles: exact
    EXPECT_EQ(back[i].b_g, states[i].b_g);
    EXPECT_EQ(back[i].b_a, states[i].b_a);
  }
  expect_same_poses(read_trajectory(file), to_trajectory(states));
}

TEST_F(TrajectoryFileTest, EurocHeaderHasTheSeventeenColumnNames) {
  const std::string file = path("gt.csv");
  write_euroc_groundtruth(file, {});
  std::ifstream in(file);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], ", 0), 0u);
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), 16);
  EXPECT_NE(header.find("b_a_RS_S_z [m s^-2]"), std::string::npos);
}

TEST_F(TrajectoryFileTest, EurocReadsRealFormatWithWxyzOrder) {
  // The first rows of EuRoC MH_01_easy's state_groundtruth_estimate0/data.csv.
  const std::string file = write_file(
      "data.csv",
      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
      "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
      "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n"
      "1403636580838555648,4.688319,-1.786938,0.783338,0.534108,-0.153029,-0.827383,-0.082152,"
      "-0.027876,0.033207,0.800006,-0.003172,0.021267,0.078502,-0.025266,0.136696,0.075593\n"
      "1403636580843555328,4.688177,-1.786770,0.787350,0.534640,-0.152990,-0.826976,-0.082863,"
      "-0.029272,0.033992,0.804771,-0.003172,0.021267,0.078502,-0.025266,0.136696,0.075593\n");
  const auto s = read_euroc_groundtruth(file);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].t_ns, 1403636580838555648LL);
  EXPECT_NEAR(s[0].T_w_b.translation().y(), -1.786938, 1e-15);
  const Eigen::Quaterniond expected = Eigen::Quaterniond(0.534108, -0.153029, -0.827383, -0.082152).normalized();
  EXPECT_LT(s[0].T_w_b.quaternion().angularDistance(expected), 1e-12);
  EXPECT_NEAR(s[1].v_w.z(), 0.804771, 1e-15);
  EXPECT_NEAR(s[0].b_g.z(), 0.078502, 1e-15);
  EXPECT_NEAR(s[0].b_a.y(), 0.136696, 1e-15);
  const Trajectory t = read_trajectory(file);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].t_ns, 1403636580843555328LL);
}

TEST_F(TrajectoryFileTest, MissingFileNamesTheFile) {
  const std::string file = path("does_not_exist.txt");
  expect_input_error(file, 0, "not found");
  EXPECT_THROW(read_euroc_groundtruth(file), InputError);
}

TEST_F(TrajectoryFileTest, EmptyFileIsRejected) {
  expect_input_error(write_file("empty.txt", "# only a comment\n\n"), 0, "no poses");
}

TEST_F(TrajectoryFileTest, TumWrongColumnCountNamesLine) {
  const std::string file = write_file("bad.txt",
                                      "# header\n"
                                      "1.0 0 0 0 0 0 0 1\n"
                                      "2.0 0 0 0 0 0 1\n");
  expect_input_error(file, 3, "expected 8 columns");
}

TEST_F(TrajectoryFileTest, TumNonNumberAndNanNameLine) {
  expect_input_error(write_file("word.txt", "1.0 0 0 0 0 0 0 1\n2.0 0 abc 0 0 0 0 1\n"), 2, "abc");
  expect_input_error(write_file("nan.txt", "1.0 0 0 nan 0 0 0 1\n"), 1, "nan");
  expect_input_error(write_file("inf.txt", "1.0 0 0 0 0 0 0 inf\n"), 1, "inf");
  expect_input_error(write_file("time.txt", "1.0x 0 0 0 0 0 0 1\n"), 1, "1.0x");
}

TEST_F(TrajectoryFileTest, TumBadQuaternionNamesLine) {
  expect_input_error(write_file("zero.txt", "1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 0 0\n"), 2, "quaternion");
  expect_input_error(write_file("half.txt", "1.0 0 0 0 0 0 0 0.5\n"), 1, "quaternion");
}

TEST_F(TrajectoryFileTest, OutOfOrderAndDuplicateTimestampsNameLine) {
  expect_input_error(write_file("order.txt", "1.0 0 0 0 0 0 0 1\n3.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 0 1\n"), 3,
                     "out of order");
  expect_input_error(write_file("dup.txt", "1.0 0 0 0 0 0 0 1\n\n1.000000000 0 0 0 0 0 0 1\n"), 3, "duplicate");
  const std::string csv = write_file("order.csv",
                                     "#timestamp,...\n"
                                     "200,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0\n"
                                     "100,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0\n");
  expect_input_error(csv, 3, "out of order");
}

TEST_F(TrajectoryFileTest, EurocMalformedRowsNameLine) {
  const std::string head = "#timestamp, p_RS_R_x [m], ...\n100,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0\n";
  expect_input_error(write_file("cols.csv", head + "200,0,0,0,1,0,0,0\n"), 3, "expected 17 columns");
  expect_input_error(write_file("num.csv", head + "200,0,0,0,1,0,0,0,0,0,x,0,0,0,0,0,0\n"), 3, "velocity");
  expect_input_error(write_file("nan.csv", head + "200,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,NaN\n"), 3, "NaN");
  // EuRoC timestamps are integer nanoseconds.
  expect_input_error(write_file("t.csv", head + "200.5,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0\n"), 3, "200.5");
}

TEST_F(TrajectoryFileTest, WriterRejectsUnorderedTrajectory) {
  Trajectory t = random_trajectory(3, 4);
  t[2].t_ns = t[1].t_ns;
  EXPECT_THROW(write_tum_trajectory(path("x.txt"), t), Error);
  EXPECT_THROW(write_tum_trajectory((dir_ / "no_such_dir" / "x.txt").string(), random_trajectory(2, 5)), Error);
}

TEST_F(TrajectoryFileTest, NegativeAndSmallTimestampsRoundTrip) {
  Trajectory t;
  for (int64_t ns : {-1500000000LL, -1LL, 0LL, 7LL, 999999999LL, 1000000000LL}) t.push_back({ns, SE3()});
  const std::string file = path("neg.txt");
  write_tum_trajectory(file, t);
  expect_same_poses(read_tum_trajectory(file), t);
}

TEST(Trajectory, InterpolatesAPoseBetweenSamples) {
  const Trajectory poses = {{0, SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0))},
                            {10, SE3(Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ())),
                                     Eigen::Vector3d(1, 0, 0))},
                            {20, SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 2, 0))}};
  SE3 p;
  ASSERT_TRUE(interpolate_pose(poses, 5, 10, &p));
  EXPECT_NEAR(p.translation().x(), 0.5, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(p.quaternion()).angle(), 0.5, 1e-9);
  ASSERT_TRUE(interpolate_pose(poses, 20, 0, &p));
  EXPECT_NEAR(p.translation().y(), 2.0, 1e-12);
  ASSERT_TRUE(interpolate_pose(poses, 24, 5, &p));  // one sample near enough
  EXPECT_NEAR(p.translation().y(), 2.0, 1e-12);
  EXPECT_FALSE(interpolate_pose(poses, 40, 5, &p));
  EXPECT_FALSE(interpolate_pose(poses, 5, 4, &p));
}

}  // namespace
}  // namespace geoflow
