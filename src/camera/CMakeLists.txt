geoflow_module(camera DEPS geoflow::geometry)
