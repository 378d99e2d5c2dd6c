geoflow_module(imu DEPS geoflow::geometry Ceres::ceres)
