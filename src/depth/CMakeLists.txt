geoflow_module(depth DEPS geoflow::camera geoflow::geometry ${OpenCV_LIBS})
