geoflow_module(io DEPS geoflow::camera geoflow::imu ${GEOFLOW_YAML_TARGET} ${OpenCV_LIBS})
