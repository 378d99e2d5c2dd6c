geoflow_module(backend DEPS geoflow::camera geoflow::imu Ceres::ceres)
