geoflow_module(system DEPS geoflow::tracking geoflow::mapping geoflow::loop geoflow::io geoflow::features Threads::Threads)
if(TARGET test_system)
  # End-to-end tests render their own simulator sequences and score them against ground truth.
  target_link_libraries(test_system PRIVATE geoflow::sim geoflow::eval)
endif()
