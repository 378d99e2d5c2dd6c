geoflow_module(map DEPS geoflow::features geoflow::imu)
