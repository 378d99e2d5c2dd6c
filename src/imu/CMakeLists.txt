geoflow_module(imu DEPS geoflow::geometry Ceres::ceres)
if(TARGET test_imu)
  # real_imu_test reads the EuRoC files with io's readers (io depends on imu, not the reverse).
  target_link_libraries(test_imu PRIVATE geoflow::io)
endif()
