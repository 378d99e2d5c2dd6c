geoflow_module(geometry DEPS geoflow::common Eigen3::Eigen)
