# One library per module: every .cpp in src/<module>/ (recursively), headers beside them,
# included as "<module>/<file>.h" from src/. Tests: every *_test.cpp in tests/<module>/
# becomes part of one test executable per module, registered with ctest test by test.
include(GoogleTest)

set(GEOFLOW_WARNINGS -Wall -Wextra -Werror -Wno-deprecated-declarations)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  # -Werror is gcc's contract (the normal build); clang's sanitizer and fuzz builds only show them.
  list(APPEND GEOFLOW_WARNINGS -Wno-error)
endif()

function(geoflow_module name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE _sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
  set(_target geoflow_${name})
  if(_sources)
    add_library(${_target} STATIC ${_sources})
    target_include_directories(${_target} PUBLIC "${PROJECT_SOURCE_DIR}/src")
    target_link_libraries(${_target} PUBLIC ${ARG_DEPS})
    target_compile_options(${_target} PRIVATE ${GEOFLOW_WARNINGS})
  else()
    add_library(${_target} INTERFACE)
    target_include_directories(${_target} INTERFACE "${PROJECT_SOURCE_DIR}/src")
    target_link_libraries(${_target} INTERFACE ${ARG_DEPS})
  endif()
  add_library(geoflow::${name} ALIAS ${_target})

  set(_test_dir "${PROJECT_SOURCE_DIR}/tests/${name}")
  if(GEOFLOW_BUILD_TESTS AND EXISTS "${_test_dir}")
    file(GLOB_RECURSE _tests CONFIGURE_DEPENDS "${_test_dir}/*_test.cpp")
    if(_tests)
      add_executable(test_${name} ${_tests})
      target_link_libraries(test_${name} PRIVATE ${_target} GTest::gtest_main GTest::gmock)
      target_include_directories(test_${name} PRIVATE "${PROJECT_SOURCE_DIR}/tests")
      target_compile_options(test_${name} PRIVATE ${GEOFLOW_WARNINGS})
      target_compile_definitions(test_${name} PRIVATE
        GEOFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
        GEOFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        GEOFLOW_BINARY_DIR="${PROJECT_BINARY_DIR}")
      gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${name})
    endif()
  endif()
endfunction()
