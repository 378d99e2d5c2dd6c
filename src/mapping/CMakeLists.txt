geoflow_module(mapping DEPS geoflow::map geoflow::backend geoflow::features geoflow::geometry geoflow::depth)
if(TARGET test_mapping)
  # The tests run on the feature-level simulator (src/sim is added after this directory).
  target_link_libraries(test_mapping PRIVATE geoflow::sim)
endif()
