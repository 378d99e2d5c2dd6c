geoflow_module(features DEPS geoflow::camera ${OpenCV_LIBS})
