geoflow_module(eval DEPS geoflow::geometry geoflow::io nlohmann_json::nlohmann_json)
