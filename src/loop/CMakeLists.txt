geoflow_module(loop DEPS geoflow::map geoflow::backend geoflow::features geoflow::geometry opengv)
if(TARGET test_loop)
  # The tests render simulator views and draw feature-level scenarios (src/sim is added later;
  # target names resolve at generate time). src/loop itself does not depend on sim.
  target_link_libraries(test_loop PRIVATE geoflow::sim)
endif()
