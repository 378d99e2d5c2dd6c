geoflow_module(camera DEPS geoflow::geometry)
# The library depends on geometry only; its tests compare against OpenCV's projectPoints.
if(TARGET test_camera)
  target_link_libraries(test_camera PRIVATE ${OpenCV_LIBS})
endif()
