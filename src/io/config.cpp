#include "io/config.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "io/yaml_util.h"

namespace geoflow {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxOffsetS = 1e9;

struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;
  bool hi_open = false;
};

Range closed(double lo, double hi) { return {lo, hi, false, false}; }
Range above(double lo, double hi = kInf) { return {lo, hi, true, false}; }
Range at_least(double lo) { return {lo, kInf, false, false}; }

std::string number_text(double v, bool integer) {
  if (integer && std::abs(v) < 9e15) return std::to_string(static_cast<int64_t>(v));
  return format_double_exact(v);
}

// "" when v is inside r, otherwise what the rule is.
std::string range_violation(double v, const Range& r, bool integer) {
  const bool low_ok = r.lo_open ? v > r.lo : v >= r.lo;
  const bool high_ok = r.hi_open ? v < r.hi : v <= r.hi;
  if (low_ok && high_ok) return "";
  const std::string got = ", got " + number_text(v, integer);
  if (std::isinf(r.hi)) return std::string("must be ") + (r.lo_open ? "> " : ">= ") + number_text(r.lo, integer) + got;
  if (std::isinf(r.lo)) return std::string("must be ") + (r.hi_open ? "< " : "<= ") + number_text(r.hi, integer) + got;
  return std::string("must be in ") + (r.lo_open ? "(" : "[") + number_text(r.lo, integer) + ", " +
         number_text(r.hi, integer) + (r.hi_open ? ")" : "]") + got;
}

std::string choice_violation(const std::string& v, const std::vector<std::string>& choices) {
  if (choices.empty() || std::find(choices.begin(), choices.end(), v) != choices.end()) return "";
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : " | ") + c;
  return "must be one of " + list + ", got '" + v + "'";
}

class ConfigVisitor {
 public:
  virtual ~ConfigVisitor() = default;
  virtual void section(const char* name, const char* help) = 0;
  virtual void field(const char* key, std::string& v, const std::vector<std::string>& choices, const char* help) = 0;
  virtual void field(const char* key, double& v, Range r, const char* help) = 0;
  virtual void field(const char* key, int& v, Range r, const char* help) = 0;
  virtual void field(const char* key, int64_t& v, Range r, const char* help) = 0;
  virtual void field(const char* key, bool& v, const char* help) = 0;
  virtual void field(const char* key, std::optional<double>& v, Range r, const char* help) = 0;
  virtual void end() {}
};

// The one list of every option: loading, validation, describe() and writing all walk it.
void visit_config(SystemConfig& c, ConfigVisitor& v) {
  v.section("run", "how the pipeline runs");
  v.field("mode", c.run.mode, {"deterministic", "realtime"}, "deterministic: stages in turn, reproducible; realtime: threads");
  v.field("seed", c.run.seed, at_least(0), "seed of every random draw");
  v.field("threads", c.run.threads, closed(0, 256), "worker threads; 0 = hardware concurrency");
  v.field("mapping_backlog", c.run.mapping_backlog, closed(0, 1000),
          "realtime: keyframes local mapping may have pending before the tracker waits; 0 = never wait (live)");
  v.field("wait_for_local_ba", c.run.wait_for_local_ba,
          "realtime: the tracker waits until local mapping is done with each keyframe it makes (the map deterministic mode tracks on)");

  v.section("dataset", "input recording");
  v.field("format", c.dataset.format, {"euroc", "tum", "kitti"},
          "euroc (ASL folders, N cameras) | tum (TUM RGB-D) | kitti (KITTI odometry sequence)");
  v.field("sync_tolerance_ms", c.dataset.sync_tolerance_ms, closed(0.0, 1000.0), "camera timestamps within this form one multi-frame");
  v.field("depth_tolerance_ms", c.dataset.depth_tolerance_ms, closed(0.0, 1000.0), "depth <-> image association window");
  // Offsets are int64 nanoseconds inside (9.2e9 s at most); 1e9 s (31 years) is far beyond any recording.
  v.field("start_s", c.dataset.start_s, closed(0.0, kMaxOffsetS), "skip frames before first frame + start_s");
  v.field("end_s", c.dataset.end_s, closed(-kInf, kMaxOffsetS), "stop after first frame + end_s; < 0 = to the end");
  v.field("grayscale", c.dataset.grayscale, "convert colour images to gray");
  v.field("image_bits", c.dataset.image_bits, closed(0, 16),
          "bits in use of 16-bit intensity images (e.g. 12); 0 = detected from each camera's first image");
  v.field("tum_intrinsics", c.dataset.tum_intrinsics, {"", "fr1", "fr2", "fr3", "ros"}, "TUM without camchain.yaml: fr1|fr2|fr3|ros; empty = from the folder name");
  v.field("camera_count", c.dataset.camera_count, closed(0, 64), "use the first N cameras only (1: monocular); 0 = all");

  v.section("imu", "inertial measurements");
  v.field("use_imu", c.imu.use_imu, "false: visual-only even with an IMU");
  v.field("gyroscope_noise_density", c.imu.gyroscope_noise_density, above(0.0), "rad/s/sqrt(Hz); unset = the dataset's");
  v.field("gyroscope_random_walk", c.imu.gyroscope_random_walk, above(0.0), "rad/s^2/sqrt(Hz); unset = the dataset's");
  v.field("accelerometer_noise_density", c.imu.accelerometer_noise_density, above(0.0), "m/s^2/sqrt(Hz); unset = the dataset's");
  v.field("accelerometer_random_walk", c.imu.accelerometer_random_walk, above(0.0), "m/s^3/sqrt(Hz); unset = the dataset's");
  v.field("gravity_magnitude", c.imu.gravity_magnitude, closed(9.7, 9.9), "m/s^2");

  v.section("features", "keypoints and descriptors");
  v.field("frontend", c.features.frontend, {"orb", "nn"}, "orb (ORB + bag of words) | nn (SuperPoint + LightGlue + MixVPR)");
  v.field("max_keypoints_per_camera", c.features.max_keypoints_per_camera, closed(10, 20000), "");
  v.field("pyramid_levels", c.features.pyramid_levels, closed(1, 16), "");
  v.field("scale_factor", c.features.scale_factor, above(1.0, 4.0), "pyramid scale between levels");
  v.field("fast_threshold", c.features.fast_threshold, closed(1, 255), "FAST threshold");
  v.field("min_fast_threshold", c.features.min_fast_threshold, closed(1, 255), "fallback FAST threshold in empty cells");
  v.field("grid_cell_px", c.features.grid_cell_px, closed(4, 1000), "keypoints are spread over cells of this size");
  v.field("nn_model_dir", c.features.nn_model_dir, {}, "TorchScript models for frontend nn");
  v.field("nn_keypoint_threshold", c.features.nn_keypoint_threshold, above(0.0, 1.0), "SuperPoint score threshold");

  v.section("tracking", "frame-to-frame tracking");
  v.field("klt_window", c.tracking.klt_window, closed(3, 101), "Lucas-Kanade window, odd, pixels");
  v.field("klt_levels", c.tracking.klt_levels, closed(0, 8), "pyramid levels above the image");
  v.field("klt_max_iterations", c.tracking.klt_max_iterations, closed(1, 1000), "");
  v.field("klt_forward_backward_px", c.tracking.klt_forward_backward_px, above(0.0), "forward-backward flow check");
  v.field("anchor_alignment", c.tracking.anchor_alignment,
          "align map-point tracks to the warped patch where they began (no flow drift)");
  v.field("epipolar_threshold_deg", c.tracking.epipolar_threshold_deg, above(0.0, 45.0), "cross-view bearing to epipolar plane angle");
  v.field("reprojection_threshold_px", c.tracking.reprojection_threshold_px, above(0.0), "inlier threshold of motion-only BA and PnP");
  v.field("search_radius_px", c.tracking.search_radius_px, above(0.0), "stage 1 search window");
  v.field("descriptor_max_distance", c.tracking.descriptor_max_distance, closed(0, 256), "ORB Hamming distance of a match");
  v.field("descriptor_ratio", c.tracking.descriptor_ratio, above(0.0, 1.0), "best / second-best ratio");
  v.field("min_tracked_per_camera", c.tracking.min_tracked_per_camera, at_least(0), "below this a camera is lost");
  v.field("min_tracked_total", c.tracking.min_tracked_total, at_least(1), "below this tracking is lost");
  v.field("max_tracks_per_camera", c.tracking.max_tracks_per_camera, closed(10, 5000), "flow tracks kept per camera");
  v.field("reattach_below_ratio", c.tracking.reattach_below_ratio, closed(0.0, 1.0),
          "re-attach the local map when fewer tracks than this share of max_tracks_per_camera have a map point");

  v.section("mapping", "keyframes and local bundle adjustment");
  v.field("keyframe_parallax_px", c.mapping.keyframe_parallax_px, above(0.0), "mean parallax that makes a new keyframe");
  v.field("keyframe_max_interval_s", c.mapping.keyframe_max_interval_s, above(0.0), "a keyframe at least this often");
  v.field("keyframe_min_tracked_ratio", c.mapping.keyframe_min_tracked_ratio, closed(0.0, 1.0), "new keyframe below this tracked share");
  v.field("local_window_size", c.mapping.local_window_size, closed(2, 1000), "keyframes in local VI-BA");
  v.field("local_ba_iterations", c.mapping.local_ba_iterations, closed(1, 1000), "");
  v.field("min_triangulation_angle_deg", c.mapping.min_triangulation_angle_deg, above(0.0, 90.0), "");
  v.field("redundant_keyframe_ratio", c.mapping.redundant_keyframe_ratio, above(0.0, 1.0), "culling: share of points seen by 3 others");
  v.field("fuse_neighbours", c.mapping.fuse_neighbours, "fuse duplicate points of a new keyframe and its covisible neighbours");

  v.section("loop", "loop closure");
  v.field("enabled", c.loop.enabled, "");
  v.field("min_inliers", c.loop.min_inliers, closed(3, 100000), "generalized-PnP inliers to accept a loop");
  v.field("candidates", c.loop.candidates, closed(1, 100), "database hits verified per query");
  v.field("min_keyframe_gap", c.loop.min_keyframe_gap, at_least(0), "candidates at least this many keyframes old");
  v.field("ransac_iterations", c.loop.ransac_iterations, closed(1, 1000000), "");
  v.field("ransac_threshold_px", c.loop.ransac_threshold_px, above(0.0), "");
  v.field("global_ba", c.loop.global_ba, "global BA after the pose graph");
  v.field("global_ba_iterations", c.loop.global_ba_iterations, closed(1, 1000), "solver iterations of the global BA");
  v.field("global_ba_max_keyframes", c.loop.global_ba_max_keyframes, at_least(0),
          "above this many keyframes a loop's BA covers its welded area only (0 = always the whole map)");
  v.field("vocabulary", c.loop.vocabulary, {}, "vocabulary file, DBoW2 text or geoflow binary (\"\" = no loop closure)");
  v.field("retrieval", c.loop.retrieval, {"unified", "reference_camera"}, "place vector: all cameras or camera 0");
  v.field("consistency_queries", c.loop.consistency_queries, closed(1, 100), "consecutive keyframes finding the same place");
  v.field("min_time_gap_s", c.loop.min_time_gap_s, at_least(0.0), "candidates at least this much older");
  v.field("keyframes_after_loop", c.loop.keyframes_after_loop, at_least(0), "keyframes not queried after a loop");
  v.field("adapt_vocabulary", c.loop.adapt_vocabulary, "retrain the vocabulary on the map's keyframes at doublings");

  v.section("depth", "depth images");
  v.field("use_depth", c.depth.use_depth, "use depth when the dataset has it");
  v.field("depth_scale", c.depth.depth_scale, above(0.0), "16-bit PNG units per metre");
  v.field("min_depth_m", c.depth.min_depth_m, at_least(0.0), "depth below is missing");
  v.field("max_depth_m", c.depth.max_depth_m, above(0.0), "depth above is missing");
  v.field("gicp_max_correspondence_m", c.depth.gicp_max_correspondence_m, above(0.0), "");
  v.field("gicp_max_iterations", c.depth.gicp_max_iterations, closed(1, 1000), "");

  v.section("output", "results");
  v.field("trajectory_frame", c.output.trajectory_frame, {"body", "camera"}, "body (IMU) | camera");
  v.field("trajectory_camera", c.output.trajectory_camera, closed(0, 63), "camera when trajectory_frame is camera");
  v.field("keyframes_only", c.output.keyframes_only, "write keyframe poses only");
  v.end();
}

// Rules between options: (key path, message) of the first one broken.
std::optional<std::pair<std::string, std::string>> consistency_violation(const SystemConfig& c) {
  if (c.features.min_fast_threshold > c.features.fast_threshold) {
    return std::make_pair(std::string("features.min_fast_threshold"),
                          "must be <= fast_threshold (" + std::to_string(c.features.fast_threshold) +
                              "), got " + std::to_string(c.features.min_fast_threshold));
  }
  if (c.tracking.klt_window % 2 == 0) {
    return std::make_pair(std::string("tracking.klt_window"),
                          "must be odd, got " + std::to_string(c.tracking.klt_window));
  }
  if (c.dataset.end_s >= 0.0 && c.dataset.end_s <= c.dataset.start_s) {
    return std::make_pair(std::string("dataset.end_s"),
                          "must be > start_s (" + format_double_exact(c.dataset.start_s) +
                              ") or negative (to the end), got " + format_double_exact(c.dataset.end_s));
  }
  if (c.dataset.image_bits != 0 && c.dataset.image_bits < 9) {
    return std::make_pair(std::string("dataset.image_bits"),
                          "must be 0 (detected) or 9..16 (16-bit images), got " + std::to_string(c.dataset.image_bits));
  }
  if (c.depth.min_depth_m >= c.depth.max_depth_m) {
    return std::make_pair(std::string("depth.min_depth_m"),
                          "must be < max_depth_m (" + format_double_exact(c.depth.max_depth_m) + "), got " +
                              format_double_exact(c.depth.min_depth_m));
  }
  return std::nullopt;
}

class Loader : public ConfigVisitor {
 public:
  Loader(const YamlNode& root, SystemConfig* config) : root_(root), config_(config) {
    if (!root_.is_null() && !root_.is_map()) root_.fail("expected a map of sections (run, dataset, ...)");
  }

  void section(const char* name, const char*) override {
    finish_section();
    section_name_ = name;
    section_names_.push_back(name);
    section_.reset();
    if (root_.is_map()) {
      std::optional<YamlNode> s = root_.optional_child(name);
      if (s && !s->is_null()) {
        if (!s->is_map()) s->fail("expected a map of options, got a " + std::string(s->is_sequence() ? "sequence" : "value"));
        section_ = s;
      }
    }
  }

  void field(const char* key, std::string& v, const std::vector<std::string>& choices, const char*) override {
    if (auto n = node(key)) {
      v = n->is_null() ? std::string() : n->as_string();
      check(*n, choice_violation(v, choices));
    }
  }
  void field(const char* key, double& v, Range r, const char*) override {
    if (auto n = node(key)) {
      v = n->as_double();
      check(*n, range_violation(v, r, false));
    }
  }
  void field(const char* key, int& v, Range r, const char*) override {
    if (auto n = node(key)) {
      v = n->as_int();
      check(*n, range_violation(v, r, true));
    }
  }
  void field(const char* key, int64_t& v, Range r, const char*) override {
    if (auto n = node(key)) {
      v = n->as_int64();
      check(*n, range_violation(static_cast<double>(v), r, true));
    }
  }
  void field(const char* key, bool& v, const char*) override {
    if (auto n = node(key)) v = n->as_bool();
  }
  void field(const char* key, std::optional<double>& v, Range r, const char*) override {
    if (auto n = node(key)) {
      if (n->is_null()) {
        v.reset();
      } else {
        v = n->as_double();
        check(*n, range_violation(*v, r, false));
      }
    }
  }
  void end() override {
    finish_section();
    if (root_.is_map()) root_.check_keys(section_names_);
  }

 private:
  std::optional<YamlNode> node(const char* key) {
    section_keys_.push_back(key);
    if (!section_) return std::nullopt;
    std::optional<YamlNode> n = section_->optional_child(key);
    if (n) config_->keys_from_file.push_back(section_name_ + "." + key);
    return n;
  }
  static void check(const YamlNode& n, const std::string& violation) {
    if (!violation.empty()) n.fail(violation);
  }
  void finish_section() {
    if (section_) section_->check_keys(section_keys_);
    section_keys_.clear();
  }

  YamlNode root_;
  SystemConfig* config_;
  std::string section_name_;
  std::optional<YamlNode> section_;
  std::vector<std::string> section_keys_;
  std::vector<std::string> section_names_;
};

class Validator : public ConfigVisitor {
 public:
  explicit Validator(std::string source) : source_(std::move(source)) {}
  void section(const char* name, const char*) override { section_ = name; }
  void field(const char* key, std::string& v, const std::vector<std::string>& choices, const char*) override {
    report(key, choice_violation(v, choices));
  }
  void field(const char* key, double& v, Range r, const char*) override {
    report(key, std::isfinite(v) ? range_violation(v, r, false) : "must be finite");
  }
  void field(const char* key, int& v, Range r, const char*) override { report(key, range_violation(v, r, true)); }
  void field(const char* key, int64_t& v, Range r, const char*) override {
    report(key, range_violation(static_cast<double>(v), r, true));
  }
  void field(const char*, bool&, const char*) override {}
  void field(const char* key, std::optional<double>& v, Range r, const char*) override {
    if (v) report(key, std::isfinite(*v) ? range_violation(*v, r, false) : "must be finite");
  }

 private:
  void report(const char* key, const std::string& violation) const {
    if (!violation.empty()) throw Error("config (" + source_ + "): " + section_ + "." + key + ": " + violation);
  }
  std::string source_;
  std::string section_;
};

std::string value_text(const std::string& v) { return v.empty() ? "\"\"" : yaml_quote(v); }
std::string value_text(double v) { return format_double_exact(v); }
std::string value_text(int64_t v) { return std::to_string(v); }
std::string value_text(bool v) { return v ? "true" : "false"; }

// Writes either describe()'s listing or loadable YAML.
class Printer : public ConfigVisitor {
 public:
  Printer(const SystemConfig& config, bool yaml) : config_(config), yaml_(yaml) {}
  void section(const char* name, const char* help) override {
    section_ = name;
    if (yaml_) {
      text_ += (text_.empty() ? "" : "\n") + std::string("# ") + help + "\n";
    }
    text_ += std::string(name) + ":\n";
  }
  void field(const char* key, std::string& v, const std::vector<std::string>&, const char* help) override {
    line(key, value_text(v), help);
  }
  void field(const char* key, double& v, Range, const char* help) override { line(key, value_text(v), help); }
  void field(const char* key, int& v, Range, const char* help) override {
    line(key, value_text(static_cast<int64_t>(v)), help);
  }
  void field(const char* key, int64_t& v, Range, const char* help) override { line(key, value_text(v), help); }
  void field(const char* key, bool& v, const char* help) override { line(key, value_text(v), help); }
  void field(const char* key, std::optional<double>& v, Range, const char* help) override {
    if (v) {
      line(key, value_text(*v), help);
    } else if (yaml_) {
      text_ += std::string("  # ") + key + ":   # " + help + "\n";
    } else {
      line(key, "(dataset value)", "");
    }
  }
  const std::string& text() const { return text_; }

 private:
  void line(const char* key, const std::string& value, const char* help) {
    text_ += std::string("  ") + key + ": " + value;
    if (yaml_) {
      if (help[0] != '\0') text_ += "  # " + std::string(help);
    } else {
      const std::string path = section_ + "." + key;
      const auto& keys = config_.keys_from_file;
      if (std::find(keys.begin(), keys.end(), path) != keys.end()) text_ += "  *";
    }
    text_ += "\n";
  }
  const SystemConfig& config_;
  bool yaml_;
  std::string section_;
  std::string text_;
};

}  // namespace

ImuNoise ImuConfig::apply_overrides(const ImuNoise& dataset_noise) const {
  ImuNoise noise = dataset_noise;
  if (gyroscope_noise_density) noise.gyroscope_noise_density = *gyroscope_noise_density;
  if (gyroscope_random_walk) noise.gyroscope_random_walk = *gyroscope_random_walk;
  if (accelerometer_noise_density) noise.accelerometer_noise_density = *accelerometer_noise_density;
  if (accelerometer_random_walk) noise.accelerometer_random_walk = *accelerometer_random_walk;
  return noise;
}

std::string SystemConfig::describe() const {
  SystemConfig copy = *this;
  Printer printer(copy, false);
  visit_config(copy, printer);
  std::string header = "configuration from " + source;
  header += source == "defaults" ? " (every value is a default)\n"
                                 : " (values marked * were set in the file, the rest are defaults)\n";
  return header + printer.text();
}

DatasetReaderOptions SystemConfig::reader_options() const {
  DatasetReaderOptions o;
  o.sync_tolerance_ns = std::llround(dataset.sync_tolerance_ms * 1e6);
  o.depth_tolerance_ns = std::llround(dataset.depth_tolerance_ms * 1e6);
  o.depth_scale = depth.depth_scale;
  o.start_offset_ns = std::llround(dataset.start_s * 1e9);
  o.end_offset_ns = dataset.end_s < 0.0 ? -1 : std::llround(dataset.end_s * 1e9);
  o.grayscale = dataset.grayscale;
  o.image_bits = dataset.image_bits;
  o.tum_intrinsics = dataset.tum_intrinsics;
  return o;
}

SystemConfig default_system_config() { return SystemConfig(); }

namespace {

SystemConfig config_from_yaml(const YamlNode& root, const std::string& name) {
  SystemConfig config;
  config.source = name;
  Loader loader(root, &config);
  visit_config(config, loader);
  if (auto violation = consistency_violation(config)) {
    const std::string& key_path = violation->first;
    const std::string section = key_path.substr(0, key_path.find('.'));
    const std::string key = key_path.substr(key_path.find('.') + 1);
    int line = 0;  // the line of the offending key when the file has it
    if (root.is_map()) {
      if (auto s = root.optional_child(section)) {
        if (s->is_map()) {
          if (auto k = s->optional_child(key)) line = k->line();
        }
      }
    }
    throw InputError(name, key_path + ": " + violation->second, line);
  }
  return config;
}

}  // namespace

SystemConfig parse_system_config(const std::string& text, const std::string& name) {
  return config_from_yaml(parse_yaml_text(text, name), name);
}

SystemConfig load_system_config(const std::string& path) {
  return config_from_yaml(load_yaml_file(path), path);
}

void validate_system_config(const SystemConfig& config) {
  SystemConfig copy = config;
  Validator validator(config.source);
  visit_config(copy, validator);
  if (auto violation = consistency_violation(config)) {
    throw Error("config (" + config.source + "): " + violation->first + ": " + violation->second);
  }
}

std::string system_config_to_yaml(const SystemConfig& config) {
  SystemConfig copy = config;
  Printer printer(copy, true);
  visit_config(copy, printer);
  return "# geoflow configuration\n\n" + printer.text();
}

}  // namespace geoflow
