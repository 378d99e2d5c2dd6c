// EuRoC ASL CSV files: camera/depth image lists (`#timestamp [ns],filename`) and IMU samples
// (`#timestamp [ns],w_RS_S_x ... a_RS_S_z`), read strictly (line numbers in errors) and written.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "imu/imu_types.h"

namespace geoflow {

struct EurocImageEntry {
  int64_t t_ns = 0;
  std::string filename;  // relative to the data/ folder beside data.csv
  int line = 0;          // line in data.csv (0 when not read from a file)
};

// Rows `t_ns,filename`; timestamps strictly increasing (out-of-order or duplicate -> InputError
// with file and line). A missing filename column is rejected too.
std::vector<EurocImageEntry> read_euroc_image_csv(const std::string& path);
void write_euroc_image_csv(const std::string& path, const std::vector<EurocImageEntry>& entries);

// Rows `t_ns,wx,wy,wz,ax,ay,az` (rad/s, m/s^2), strictly increasing timestamps, finite values.
ImuSamples read_euroc_imu_csv(const std::string& path);
// Writes EuRoC's header and one row per sample; doubles read back exactly.
void write_euroc_imu_csv(const std::string& path, const ImuSamples& samples);

}  // namespace geoflow
