find_package(Threads REQUIRED)
geoflow_module(tracking DEPS geoflow::map geoflow::backend geoflow::features geoflow::geometry
               geoflow::imu geoflow::io geoflow::depth Threads::Threads ${OpenCV_LIBS})
if(TARGET test_tracking)
  target_link_libraries(test_tracking PRIVATE geoflow::sim)
endif()
