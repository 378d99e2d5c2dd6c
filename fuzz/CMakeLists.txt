# libFuzzer targets (GEOFLOW_FUZZ=ON, clang): one per reader; scripts/fuzz.sh builds and runs them.
set(_fuzz_targets
  camchain=geoflow::io
  euroc_csv=geoflow::io
  tum_lists=geoflow::io
  kitti=geoflow::io
  config=geoflow::io
  map=geoflow::map
  vocabulary=geoflow::features)
foreach(_entry IN LISTS _fuzz_targets)
  string(REPLACE "=" ";" _parts "${_entry}")
  list(GET _parts 0 _name)
  list(GET _parts 1 _lib)
  add_executable(fuzz_${_name} fuzz_${_name}.cpp)
  target_link_libraries(fuzz_${_name} PRIVATE ${_lib})
  target_include_directories(fuzz_${_name} PRIVATE "${PROJECT_SOURCE_DIR}")
  target_compile_options(fuzz_${_name} PRIVATE ${GEOFLOW_WARNINGS})
  target_link_options(fuzz_${_name} PRIVATE -fsanitize=fuzzer)
endforeach()

add_executable(fuzz_write_seeds write_seeds.cpp)
target_link_libraries(fuzz_write_seeds PRIVATE geoflow::map geoflow::features)
target_include_directories(fuzz_write_seeds PRIVATE "${PROJECT_SOURCE_DIR}")
