// Runs the real `geoflow eval` on trajectory files written here.
#include <gtest/gtest.h>

#include "cli_runner.h"
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <sstream>
#include <string>

namespace {

using RunResult = cli_test::CliResult;
using cli_test::run_geoflow;

// Parses "<label> rmse X m  mean X m  median X m  max X m" from the text report.
struct AteLine {
  bool found = false;
  double rmse = 0, mean = 0, median = 0, max = 0, scale = 1;
};

AteLine parse_ate_line(const std::string& text, const std::string& label) {
  AteLine a;
  const std::regex re(label + R"(\s+rmse ([0-9.]+) m\s+mean ([0-9.]+) m\s+median ([0-9.]+) m\s+max ([0-9.]+) m[^\n]*)");
  std::smatch m;
  if (!std::regex_search(text, m, re)) return a;
  a.found = true;
  a.rmse = std::stod(m[1]);
  a.mean = std::stod(m[2]);
  a.median = std::stod(m[3]);
  a.max = std::stod(m[4]);
  const std::string line = m[0];
  std::smatch s;
  if (std::regex_search(line, s, std::regex(R"(scale ([0-9.]+))"))) a.scale = std::stod(s[1]);
  return a;
}

class EvalCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           (std::string("geoflow_evalcmd_") + info->name() + "_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Ground truth on a 3-D curve; the estimate is scale * (gt shifted by an offset) + noise.
  void write_pair(double scale, double sigma, std::string* est, std::string* gt, bool euroc_gt = false) {
    *est = path("est.txt");
    *gt = path(euroc_gt ? "gt.csv" : "gt.txt");
    std::ofstream e(*est), g(*gt);
    if (euroc_gt) g << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
                       "q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], "
                       "b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
                       "b_a_RS_S_z [m s^-2]\n";
    std::mt19937_64 rng(17);
    std::normal_distribution<double> n(0.0, sigma);
    for (int i = 0; i < 400; ++i) {
      const int64_t t_ns = 1403636580000000000LL + i * 50000000LL;
      const double t = 0.05 * i;
      const double x = 3 * std::cos(0.3 * t), y = 2 * std::sin(0.4 * t), z = 0.3 * std::sin(0.2 * t);
      char line[512];
      if (euroc_gt) {
        std::snprintf(line, sizeof(line), "%lld,%.9f,%.9f,%.9f,1,0,0,0,0,0,0,0,0,0,0,0,0\n",
                      static_cast<long long>(t_ns), x, y, z);
      } else {
        std::snprintf(line, sizeof(line), "%lld.%09lld %.9f %.9f %.9f 0 0 0 1\n",
                      static_cast<long long>(t_ns / 1000000000LL), static_cast<long long>(t_ns % 1000000000LL), x,
                      y, z);
      }
      g << line;
      const int64_t te = t_ns + 3000000;  // 3 ms later
      std::snprintf(line, sizeof(line), "%lld.%09lld %.9f %.9f %.9f 0 0 0 1\n",
                    static_cast<long long>(te / 1000000000LL), static_cast<long long>(te % 1000000000LL),
                    scale * (x + 2.0) + n(rng), scale * (y - 1.0) + n(rng), scale * z + n(rng));
      e << line;
    }
  }

  std::filesystem::path dir_;
};

TEST_F(EvalCommandTest, TextAndJsonAgree) {
  std::string est, gt;
  write_pair(1.0, 0.01, &est, &gt);
  const RunResult text = run_geoflow("eval --est '" + est + "' --gt '" + gt + "'");
  ASSERT_EQ(text.exit_code, 0) << text.output;
  const AteLine se3 = parse_ate_line(text.output, R"(ATE 6-DoF \(SE3\):)");
  const AteLine sim3 = parse_ate_line(text.output, R"(ATE 7-DoF \(Sim3\):)");
  ASSERT_TRUE(se3.found) << text.output;
  ASSERT_TRUE(sim3.found) << text.output;
  EXPECT_NE(text.output.find("RPE 1 m:"), std::string::npos) << text.output;
  EXPECT_NE(text.output.find("matched: 400 of 400"), std::string::npos) << text.output;
  // 3-D noise of 1 cm per axis: rmse ~ 1.7 cm.
  EXPECT_NEAR(se3.rmse, 0.01 * std::sqrt(3.0), 0.003);

  const std::string json_file = path("report.json");
  const RunResult js = run_geoflow("eval --est '" + est + "' --gt '" + gt + "' --json --json-out '" + json_file + "'");
  ASSERT_EQ(js.exit_code, 0) << js.output;
  const nlohmann::json j = nlohmann::json::parse(js.output);
  EXPECT_NEAR(j["ate"]["se3"]["rmse"].get<double>(), se3.rmse, 1e-6);
  EXPECT_NEAR(j["ate"]["se3"]["mean"].get<double>(), se3.mean, 1e-6);
  EXPECT_NEAR(j["ate"]["se3"]["median"].get<double>(), se3.median, 1e-6);
  EXPECT_NEAR(j["ate"]["se3"]["max"].get<double>(), se3.max, 1e-6);
  EXPECT_NEAR(j["ate"]["sim3"]["rmse"].get<double>(), sim3.rmse, 1e-6);
  EXPECT_NEAR(j["ate"]["sim3"]["scale"].get<double>(), sim3.scale, 1e-6);
  EXPECT_EQ(j["matched"]["count"].get<int>(), 400);
  EXPECT_DOUBLE_EQ(j["matched"]["fraction"].get<double>(), 1.0);
  EXPECT_TRUE(j["rpe"].is_array());
  EXPECT_FALSE(j["ate"].contains("none"));
  std::ifstream in(json_file);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(nlohmann::json::parse(ss.str()), j);
}

TEST_F(EvalCommandTest, Sim3ScaleAndNoneAlignment) {
  std::string est, gt;
  write_pair(1.3, 0.0, &est, &gt);
  const RunResult r = run_geoflow("eval --est '" + est + "' --gt '" + gt + "' --align sim3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  // The estimate is 1.3 x the ground truth, so the alignment scales it by 1/1.3.
  EXPECT_NEAR(j["ate"]["sim3"]["scale"].get<double>(), 1.0 / 1.3, 1e-6);
  EXPECT_LT(j["ate"]["sim3"]["rmse"].get<double>(), 1e-6);
  EXPECT_GT(j["ate"]["se3"]["rmse"].get<double>(), 0.1);
  EXPECT_EQ(j["alignment"], "sim3");

  const RunResult none = run_geoflow("eval --est '" + est + "' --gt '" + gt + "' --align none");
  ASSERT_EQ(none.exit_code, 0) << none.output;
  EXPECT_TRUE(parse_ate_line(none.output, "ATE none:").found) << none.output;
  EXPECT_TRUE(parse_ate_line(none.output, R"(ATE 6-DoF \(SE3\):)").found);
}

TEST_F(EvalCommandTest, EurocGroundTruthIsAutoDetected) {
  std::string est, gt;
  write_pair(1.0, 0.0, &est, &gt, true);
  const RunResult r = run_geoflow("eval --est '" + est + "' --gt '" + gt + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["matched"]["count"].get<int>(), 400);
  EXPECT_LT(j["ate"]["se3"]["rmse"].get<double>(), 1e-6);
}

TEST_F(EvalCommandTest, MaxDtIsHonoured) {
  std::string est, gt;
  write_pair(1.0, 0.0, &est, &gt);
  // The estimate is 3 ms late: a 2 ms window matches nothing.
  const RunResult r = run_geoflow("eval --est '" + est + "' --gt '" + gt + "' --max-dt 0.002");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("only 0 of 400"), std::string::npos) << r.output;
}

TEST_F(EvalCommandTest, MissingFileIsNamed) {
  std::string est, gt;
  write_pair(1.0, 0.0, &est, &gt);
  const std::string missing = path("missing_traj.txt");
  const RunResult r = run_geoflow("eval --est '" + missing + "' --gt '" + gt + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find(missing), std::string::npos) << r.output;
}

TEST_F(EvalCommandTest, MalformedFileNamesFileAndLine) {
  std::string est, gt;
  write_pair(1.0, 0.0, &est, &gt);
  const std::string bad = path("bad.txt");
  std::ofstream(bad) << "# comment\n1.0 0 0 0 0 0 0 1\n2.0 0 0 zero 0 0 0 1\n";
  const RunResult r = run_geoflow("eval --est '" + bad + "' --gt '" + gt + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(bad + ":3:"), std::string::npos) << r.output;
}

TEST_F(EvalCommandTest, BadAlignmentIsAnError) {
  std::string est, gt;
  write_pair(1.0, 0.0, &est, &gt);
  const RunResult r = run_geoflow("eval --est '" + est + "' --gt '" + gt + "' --align affine");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("affine"), std::string::npos) << r.output;
}

}  // namespace
