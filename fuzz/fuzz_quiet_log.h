// Fuzz-target helper: libFuzzer's start-up hook turns geoflow's log off; a warning per input
// (say "no T_cam_imu") would cost most of the time and flood the run's log.
#pragma once

#include <spdlog/spdlog.h>

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  spdlog::set_level(spdlog::level::off);
  return 0;
}
