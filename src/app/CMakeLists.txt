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

# The default place-recognition vocabulary (docs/vocabulary.md), trained by the build from real
# photographs that Debian packages ship (data/vocabulary/photos.txt) and found by geoflow at
# <bin>/../share/geoflow/ (src/app/default_vocabulary.h). The target runs at every build but
# its script only retrains when the key (manifest, the parameters below, format version)
# changes, so relinking geoflow costs a hash. Without network it warns and the build goes on.
option(GEOFLOW_DEFAULT_VOCABULARY "Train the default ORB vocabulary from Debian's photographs" ON)
# k 10, L 5, 2000 features on photos downscaled to 1024 px: 214k descriptors, 92k words, 4.6 MB,
# 6 s on one core (L 6 leaves ~1 descriptor a word on 111 photos; figures in docs/vocabulary.md).
set(GEOFLOW_VOCABULARY_K 10 CACHE STRING "Default vocabulary: branching factor")
set(GEOFLOW_VOCABULARY_LEVELS 5 CACHE STRING "Default vocabulary: depth")
set(GEOFLOW_VOCABULARY_MAX_SIZE 1024 CACHE STRING "Default vocabulary: long side of the photos in px")
set(GEOFLOW_VOCABULARY_MAX_FEATURES 2000 CACHE STRING "Default vocabulary: ORB features per photo")
set(GEOFLOW_VOCABULARY_SEED 1 CACHE STRING "Default vocabulary: k-means++ seed")
set(GEOFLOW_VOCABULARY_THREADS 0 CACHE STRING "Default vocabulary: training threads (0 = all cores)")
set(GEOFLOW_DEFAULT_VOCABULARY_FILE "${PROJECT_BINARY_DIR}/share/geoflow/orb_default.gfvoc")
if(GEOFLOW_DEFAULT_VOCABULARY)
  add_custom_target(default_vocabulary ALL
    COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/make-default-vocabulary.sh" "$<TARGET_FILE:geoflow>"
            "${GEOFLOW_DEFAULT_VOCABULARY_FILE}" "${PROJECT_BINARY_DIR}/vocabulary-photos"
            ${GEOFLOW_VOCABULARY_K} ${GEOFLOW_VOCABULARY_LEVELS} ${GEOFLOW_VOCABULARY_MAX_SIZE}
            ${GEOFLOW_VOCABULARY_MAX_FEATURES} ${GEOFLOW_VOCABULARY_SEED} ${GEOFLOW_VOCABULARY_THREADS}
    COMMENT "Default vocabulary (trained only when its manifest or parameters changed)"
    USES_TERMINAL VERBATIM)
  add_dependencies(default_vocabulary geoflow)
endif()
# The system tests run loop closure with the build's vocabulary too (and skip where it is off).
if(TARGET test_system)
  target_compile_definitions(test_system PRIVATE GEOFLOW_DEFAULT_VOCABULARY_FILE="${GEOFLOW_DEFAULT_VOCABULARY_FILE}")
  if(GEOFLOW_DEFAULT_VOCABULARY)
    add_dependencies(test_system default_vocabulary)
  endif()
endif()
install(TARGETS geoflow RUNTIME DESTINATION bin)
install(FILES "${GEOFLOW_DEFAULT_VOCABULARY_FILE}" DESTINATION share/geoflow OPTIONAL)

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
    GEOFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GEOFLOW_DEFAULT_VOCABULARY_FILE="${GEOFLOW_DEFAULT_VOCABULARY_FILE}"
    GEOFLOW_VOCABULARY_K=${GEOFLOW_VOCABULARY_K}
    GEOFLOW_VOCABULARY_LEVELS=${GEOFLOW_VOCABULARY_LEVELS})
  add_dependencies(test_app geoflow)
  gtest_discover_tests(test_app DISCOVERY_TIMEOUT 60 PROPERTIES LABELS app)
endif()
