geoflow_module(features DEPS geoflow::camera ${OpenCV_LIBS})
if(TARGET test_features)
  target_link_libraries(test_features PRIVATE geoflow::sim)  # vocabulary place test renders sim images
endif()
