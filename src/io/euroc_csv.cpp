#include "io/euroc_csv.h"

#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "io/imu_checks.h"
#include "io/text_table.h"
#include "io/yaml_util.h"

namespace geoflow {

std::vector<EurocImageEntry> read_euroc_image_csv(const std::string& path) {
  std::vector<EurocImageEntry> entries;
  int64_t previous_t = 0;
  int previous_line = 0;
  for (const TextLine& line : read_text_lines(path)) {
    const std::vector<std::string> fields = split_fields(line.text, ',');
    if (fields.size() != 2 || fields[1].empty()) {
      throw InputError(path,
                       "expected 'timestamp [ns],filename' (2 fields), got " +
                           std::to_string(fields.size()) + " field(s): " + line_excerpt(line.text),
                       line.number);
    }
    EurocImageEntry entry;
    entry.t_ns = parse_int64_field(fields[0], path, line.number, "timestamp [ns]");
    entry.filename = fields[1];
    entry.line = line.number;
    check_increasing_timestamp(entry.t_ns, previous_t, previous_line, path, line.number);
    previous_t = entry.t_ns;
    previous_line = line.number;
    entries.push_back(std::move(entry));
  }
  return entries;
}

void write_euroc_image_csv(const std::string& path, const std::vector<EurocImageEntry>& entries) {
  std::ostringstream out;
  out << "#timestamp [ns],filename\n";
  for (const EurocImageEntry& e : entries) out << e.t_ns << ',' << e.filename << '\n';
  write_file_atomically(path, out.str());
}

ImuSamples read_euroc_imu_csv(const std::string& path) {
  static const char* kNames[6] = {"w_RS_S_x", "w_RS_S_y", "w_RS_S_z",
                                  "a_RS_S_x", "a_RS_S_y", "a_RS_S_z"};
  ImuSamples samples;
  int64_t previous_t = 0;
  int previous_line = 0;
  for (const TextLine& line : read_text_lines(path)) {
    const std::vector<std::string> fields = split_fields(line.text, ',');
    if (fields.size() != 7) {
      throw InputError(path,
                       "expected 7 fields (timestamp [ns], 3 gyro [rad/s], 3 accel [m/s^2]), got " +
                           std::to_string(fields.size()) + ": " + line_excerpt(line.text),
                       line.number);
    }
    ImuSample s;
    s.t_ns = parse_int64_field(fields[0], path, line.number, "timestamp [ns]");
    double v[6];
    for (int i = 0; i < 6; ++i) v[i] = parse_double_field(fields[i + 1], path, line.number, kNames[i]);
    s.gyro = Eigen::Vector3d(v[0], v[1], v[2]);
    s.accel = Eigen::Vector3d(v[3], v[4], v[5]);
    check_imu_sample(s.gyro, s.accel, path, line.number);
    check_increasing_timestamp(s.t_ns, previous_t, previous_line, path, line.number);
    previous_t = s.t_ns;
    previous_line = line.number;
    samples.push_back(s);
  }
  return samples;
}

void write_euroc_imu_csv(const std::string& path, const ImuSamples& samples) {
  std::ostringstream out;
  out << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
         "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  for (const ImuSample& s : samples) {
    out << s.t_ns;
    for (int i = 0; i < 3; ++i) out << ',' << format_double_exact(s.gyro[i]);
    for (int i = 0; i < 3; ++i) out << ',' << format_double_exact(s.accel[i]);
    out << '\n';
  }
  write_file_atomically(path, out.str());
}

}  // namespace geoflow
