# The `geoflow` program: main.cpp plus one *_command.cpp per subcommand and what they share.
file(GLOB _command_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
list(FILTER _command_sources EXCLUDE REGEX "/main\\.cpp$")
if(NOT _command_sources)
  return()
endif()
add_library(geoflow_app_commands STATIC ${_command_sources})
target_include_directories(geoflow_app_commands PUBLIC "${PROJECT_SOURCE_DIR}/src")
target_link_libraries(geoflow_app_commands PUBLIC
  geoflow::common geoflow::io geoflow::eval geoflow::sim geoflow::system CLI11::CLI11 spdlog::spdlog)
target_link_libraries(geoflow_app_commands PUBLIC geoflow::features)  # geoflow vocab
target_compile_options(geoflow_app_commands PRIVATE ${GEOFLOW_WARNINGS})

add_executable(geoflow main.cpp)
target_link_libraries(geoflow PRIVATE geoflow_app_commands)
target_compile_options(geoflow PRIVATE ${GEOFLOW_WARNINGS})
set_target_properties(geoflow PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

# Command-line tests run the real program on files they write.
file(GLOB _app_tests CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/tests/app/*_test.cpp")
if(GEOFLOW_BUILD_TESTS AND _app_tests)
  add_executable(test_app ${_app_tests})
  target_link_libraries(test_app PRIVATE geoflow_app_commands GTest::gtest_main)
  target_include_directories(test_app PRIVATE "${PROJECT_SOURCE_DIR}/tests")
  target_compile_options(test_app PRIVATE ${GEOFLOW_WARNINGS})
  target_compile_definitions(test_app PRIVATE
    GEOFLOW_BIN="$<TARGET_FILE:geoflow>"
    GEOFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
    GEOFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_app geoflow)
  gtest_discover_tests(test_app DISCOVERY_TIMEOUT 60 PROPERTIES LABELS app)
endif()
