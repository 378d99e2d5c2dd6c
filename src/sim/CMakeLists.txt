geoflow_module(sim DEPS geoflow::camera geoflow::imu geoflow::io ${OpenCV_LIBS} Threads::Threads $<IF:$<TARGET_EXISTS:TBB::tbb>,TBB::tbb,tbb>)
