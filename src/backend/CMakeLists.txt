geoflow_module(backend DEPS geoflow::camera geoflow::imu Ceres::ceres opengv)
if(TARGET test_backend)
  # The tests run on the simulator's rigs, worlds, trajectories and IMU (src/sim is added after
  # this directory; target names resolve at generate time).
  target_link_libraries(test_backend PRIVATE geoflow_sim)
endif()
