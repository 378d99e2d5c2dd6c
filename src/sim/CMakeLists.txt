geoflow_module(sim DEPS geoflow::camera geoflow::imu geoflow::io ${OpenCV_LIBS} Threads::Threads)
