// Issue 13 (hostile input): the command-line cases, one per defect (numbers as in the issue),
// each run on the real program and failing before its fix.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli_runner.h"
#include "tiny_dataset.h"

namespace {

namespace fs = std::filesystem;
using cli_test::CliResult;
using cli_test::run_geoflow;
using cli_test::shell_quoted;

using cli_test::read_file;

void write_file(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

// The poses of a TUM file: t (s) and position, and whether a "# coasted" line preceded each.
struct Pose {
  double t;
  double x, y, z;
  bool coasted;
};
std::vector<Pose> read_poses(const fs::path& p) {
  std::ifstream in(p);
  std::vector<Pose> poses;
  std::string line;
  bool coasted = false;
  while (std::getline(in, line)) {
    if (line == "# coasted") coasted = true;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    Pose pose{};
    s >> pose.t >> pose.x >> pose.y >> pose.z;
    pose.coasted = coasted;
    coasted = false;
    poses.push_back(pose);
  }
  return poses;
}

// "the first frame ran" shows as the summary; a check before the first frame prints none.
bool ran_frames(const CliResult& r) { return r.output.find("ms per frame") != std::string::npos; }

class HostileCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = cli_test::make_scratch_dir("geoflow_hostile_cli_");
  }
  static void TearDownTestSuite() {
    cli_test::remove_scratch_dir(&dir_);
  }
  static std::string path(const std::string& name) { return (*dir_ / name).string(); }
  static std::string dataset() { return cli_test::tiny_room_stereo_dataset(); }
  // A copy of the tiny dataset to spoil.
  static fs::path copy_dataset(const std::string& name) {
    const fs::path d = *dir_ / name;
    fs::copy(dataset(), d, fs::copy_options::recursive);
    return d;
  }
  static fs::path* dir_;
};

fs::path* HostileCli::dir_ = nullptr;

// Defect 2: an output that is an input destroyed it with exit 0.
TEST_F(HostileCli, OutputOntoAnInputIsRefused) {
  const fs::path ds = copy_dataset("ds_outputs");
  const fs::path list = ds / "mav0" / "cam0" / "data.csv";
  const std::string before = read_file(list);
  CliResult r = run_geoflow("run --dataset " + shell_quoted(ds.string()) + " --quiet --out " + shell_quoted(list.string()));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("is a file of the input --dataset"), std::string::npos) << r.output;
  EXPECT_EQ(read_file(list), before);

  const std::string x = path("x.txt");
  r = run_geoflow("run --dataset " + shell_quoted(ds.string()) + " --quiet --out " + shell_quoted(x) + " --stats " +
                  shell_quoted(x));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--stats " + x + " is the same file as --out " + x), std::string::npos) << r.output;
  EXPECT_FALSE(ran_frames(r)) << r.output;

  const std::string map = path("m.map");
  write_file(map, "not really a map");
  r = run_geoflow("localize --map " + shell_quoted(map) + " --dataset " + shell_quoted(ds.string()) +
                  " --vocabulary " + shell_quoted(path("none.voc")) + " --out " + shell_quoted(map));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("is the input --map"), std::string::npos) << r.output;
  EXPECT_EQ(read_file(map), "not really a map");

  const std::string est = path("est.txt");
  write_file(est, "1.0 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0 1\n3.0 2 0 0 0 0 0 1\n");
  r = run_geoflow("eval --est " + shell_quoted(est) + " --gt " + shell_quoted(est) + " --json-out " + shell_quoted(est));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--json-out " + est + " is the input --est"), std::string::npos) << r.output;
  EXPECT_EQ(read_poses(est).size(), 3u);
}

// Keeps the rows of a EuRoC CSV whose timestamp `keep` accepts (comment lines stay).
template <class Keep>
void filter_rows(const fs::path& csv, Keep keep) {
  std::istringstream in(read_file(csv));
  std::string line, out;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || keep(std::stoll(line.substr(0, line.find(','))))) out += line + "\n";
  }
  write_file(csv, out);
}

// Makes every image of the dataset stamped after `t_ns` black (the tracker loses the map there).
void blacken_after(const fs::path& ds, int64_t t_ns) {
  for (const char* cam : {"cam0", "cam1"}) {
    std::istringstream in(read_file(ds / "mav0" / cam / "data.csv"));
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#' || std::stoll(line.substr(0, line.find(','))) <= t_ns) continue;
      const fs::path png = ds / "mav0" / cam / "data" / line.substr(line.find(',') + 1);
      const cv::Mat image = cv::imread(png.string(), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(image.empty()) << png;
      cv::imwrite(png.string(), cv::Mat::zeros(image.size(), image.type()));
    }
  }
}

int64_t first_stamp(const fs::path& ds) {
  std::istringstream in(read_file(ds / "mav0" / "cam0" / "data.csv"));
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != '#') return std::stoll(line.substr(0, line.find(',')));
  }
  return 0;
}

// Defect 3: frames after a long gap got made-up poses written as tracked (a last frame stamped
// 9e18 ns: a pose 5e8 m away; a gap of seconds: coasted poses from across the gap). Coasting ends
// 1 s after the last tracked frame, and every coasted pose is marked.
TEST_F(HostileCli, NoMadeUpPoseAfterALongGap) {
  // A timestamp a day or more after the one before is refused, naming the file and line.
  const fs::path stamped = copy_dataset("ds_9e18");
  for (const char* cam : {"cam0", "cam1"}) {
    const fs::path csv = stamped / "mav0" / cam / "data.csv";
    std::string text = read_file(csv);
    const std::size_t last = text.rfind('\n', text.size() - 2) + 1;
    text = text.substr(0, last) + "9000000000000000000" + text.substr(text.find(',', last));
    write_file(csv, text);
  }
  CliResult r = run_geoflow("run --dataset " + shell_quoted(stamped.string()) + " --quiet --out " +
                            shell_quoted(path("9e18.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cam0/data.csv:62: timestamp 9000000000000000000 ns is"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(more than a day): a wrong timestamp"), std::string::npos) << r.output;

  // 1.3 s of images and IMU removed, and the images after the gap black: the tracker loses the
  // map at the first frame after the gap. Before, it coasted there for another second on a
  // prediction carried across the gap; now coasting ended 1 s after the last tracked frame.
  const fs::path gap = copy_dataset("ds_gap");
  const int64_t t0 = first_stamp(gap);
  const int64_t gap_from = t0 + 1'000'000'000, gap_to = t0 + 2'300'000'000;
  for (const char* csv : {"cam0/data.csv", "cam1/data.csv", "imu0/data.csv"}) {
    filter_rows(gap / "mav0" / csv, [&](int64_t t) { return t <= gap_from || t >= gap_to; });
  }
  blacken_after(gap, gap_from);
  const std::string gap_traj = path("gap.txt");
  r = run_geoflow("run --dataset " + shell_quoted(gap.string()) + " --deterministic --quiet --out " +
                  shell_quoted(gap_traj));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<Pose> gap_poses = read_poses(gap_traj);
  ASSERT_GT(gap_poses.size(), 15u);
  for (const Pose& p : gap_poses) EXPECT_LE(p.t, 1e-9 * static_cast<double>(gap_from) + 1e-6) << "a pose after the gap";

  // No gap, black from 1 s on: the coasted poses (up to 1 s after the last tracked frame) are
  // marked "# coasted", none lies beyond the second.
  const fs::path black = copy_dataset("ds_black");
  blacken_after(black, gap_from);
  const std::string black_traj = path("black.txt");
  r = run_geoflow("run --dataset " + shell_quoted(black.string()) + " --deterministic --quiet --out " +
                  shell_quoted(black_traj));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<Pose> poses = read_poses(black_traj);
  std::size_t coasted = 0;
  double last_tracked_t = -1.0;
  for (const Pose& p : poses) {
    const bool after_black = p.t > 1e-9 * static_cast<double>(gap_from) + 1e-6;
    EXPECT_EQ(p.coasted, after_black) << "t " << p.t;
    if (!p.coasted) last_tracked_t = p.t;
    if (p.coasted) {
      ++coasted;
      EXPECT_LE(p.t - last_tracked_t, 1.0 + 1e-6) << "coasted beyond 1 s at t " << p.t;
    }
  }
  EXPECT_GT(coasted, 5u);
  EXPECT_NE(r.output.find("coasted, marked '# coasted'"), std::string::npos) << r.output;
}

// Defect 6, through the reader: an empty IMU file ran silently visual-only, gyro 1e9 rad/s on
// every line gave 0 poses with exit 0.
TEST_F(HostileCli, ImuProblemsAreReportedByTheRun) {
  const fs::path ds = copy_dataset("ds_imu");
  const fs::path imu = ds / "mav0" / "imu0" / "data.csv";
  const std::string original = read_file(imu);
  write_file(imu, original.substr(0, original.find('\n') + 1));  // the header only
  CliResult r = run_geoflow("run --dataset " + shell_quoted(ds.string()) + " --deterministic --quiet --max-frames 5 --out " +
                            shell_quoted(path("imu.txt")));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(imu.string() + ": no IMU samples: the run is visual-only"), std::string::npos) << r.output;
  // Every gyro x set to 1e9 rad/s: refused at the first sample, naming the line.
  std::istringstream in(original);
  std::string line, spoiled;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != '#') {
      const std::size_t a = line.find(','), b = line.find(',', a + 1);
      line = line.substr(0, a + 1) + "1e9" + line.substr(b);
    }
    spoiled += line + "\n";
  }
  write_file(imu, spoiled);
  r = run_geoflow("run --dataset " + shell_quoted(ds.string()) + " --quiet --out " + shell_quoted(path("imu.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(imu.string() + ":2: gyro x = 1e+09 rad/s is beyond any real IMU"), std::string::npos)
      << r.output;
}

// Defect 4: a vocabulary path that is a directory: "internal error: basic_string::_M_create".
TEST_F(HostileCli, VocabularyThatIsAFolderNamesIt) {
  const std::string folder = path("vocab_dir");
  fs::create_directories(folder);
  CliResult r = run_geoflow("vocab info " + shell_quoted(folder));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(folder + ": is a directory, not a vocabulary file"), std::string::npos) << r.output;
  r = run_geoflow("run --dataset " + shell_quoted(dataset()) + " --quiet --vocabulary " + shell_quoted(folder) +
                  " --out " + shell_quoted(path("v.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(folder + ": is a directory"), std::string::npos) << r.output;
}

// Defect 11: a bad output folder was reported after all frames ran.
TEST_F(HostileCli, BadOutputFolderIsReportedBeforeTheFirstFrame) {
  for (const char* option : {"--out", "--stats", "--save-map"}) {
    const std::string bad = path("no_such_folder/file");
    const std::string out = std::string(option) == "--out" ? bad : path("ok.txt");
    std::string args = "run --dataset " + shell_quoted(dataset()) + " --quiet --out " + shell_quoted(out);
    if (std::string(option) != "--out") args += std::string(" ") + option + " " + shell_quoted(bad);
    const CliResult r = run_geoflow(args);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(std::string(option) + " " + bad + ": the folder"), std::string::npos) << r.output;
    EXPECT_FALSE(ran_frames(r)) << option << ": " << r.output;
  }
}

// Defects 11 and 12: a map of 0 keyframes was saved with exit 0; a failed --save-map lost the
// trajectory. Now: the map is not written, the trajectory and stats are, exit 1.
TEST_F(HostileCli, MapWithoutKeyframesIsNotSavedButTheTrajectoryIs) {
  const std::string cfg = path("mono.yaml"), traj = path("mono.txt"), stats = path("mono.json"), map = path("mono.map");
  write_file(cfg, "dataset:\n  camera_count: 1\n");
  const CliResult r = run_geoflow("run --dataset " + shell_quoted(dataset()) + " --config " + shell_quoted(cfg) +
                                  " --deterministic --quiet --max-frames 1 --out " + shell_quoted(traj) + " --stats " +
                                  shell_quoted(stats) + " --save-map " + shell_quoted(map));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--save-map " + map + " not written: the map has no keyframes"), std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(traj));
  EXPECT_TRUE(fs::exists(stats));
  EXPECT_FALSE(fs::exists(map));
}

// Defect 9: camera_count beyond the rig and trajectory_camera out of range named no file; the
// second was reported only after the whole run.
TEST_F(HostileCli, RigDependentOptionsAreCheckedNamingTheConfig) {
  const std::string cfg = path("cams.yaml");
  write_file(cfg, "dataset:\n  camera_count: 5\n");
  CliResult r = run_geoflow("run --dataset " + shell_quoted(dataset()) + " --config " + shell_quoted(cfg) +
                            " --quiet --out " + shell_quoted(path("c.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(cfg + ": dataset.camera_count is 5 but the dataset"), std::string::npos) << r.output;
  write_file(cfg, "output:\n  trajectory_frame: camera\n  trajectory_camera: 5\n");
  r = run_geoflow("run --dataset " + shell_quoted(dataset()) + " --config " + shell_quoted(cfg) + " --quiet --out " +
                  shell_quoted(path("c.txt")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(cfg + ": output.trajectory_camera is 5 but the rig has 2 camera(s)"), std::string::npos)
      << r.output;
  EXPECT_FALSE(ran_frames(r)) << r.output;
}

// Defect 12: usage errors exited 104-109 (CLI11's codes); --max-frames 99999999999999999999 ran.
TEST_F(HostileCli, UsageErrorsExitOne) {
  EXPECT_EQ(run_geoflow("run --no-such-option").exit_code, 1);
  EXPECT_EQ(run_geoflow("run --dataset x").exit_code, 1);  // --out missing
  EXPECT_EQ(run_geoflow("no-such-command").exit_code, 1);
  EXPECT_EQ(run_geoflow("--help").exit_code, 0);
  const CliResult r = run_geoflow("run --dataset " + shell_quoted(dataset()) + " --quiet --out " +
                                  shell_quoted(path("mf.txt")) + " --max-frames 99999999999999999999");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("out of range"), std::string::npos) << r.output;
  EXPECT_FALSE(ran_frames(r)) << r.output;
  EXPECT_EQ(run_geoflow("run --dataset x --out y --max-frames -3").exit_code, 1);
}

}  // namespace
