geoflow_module(common DEPS Eigen3::Eigen spdlog::spdlog)
