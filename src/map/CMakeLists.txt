geoflow_module(map DEPS geoflow::features geoflow::camera geoflow::imu)
