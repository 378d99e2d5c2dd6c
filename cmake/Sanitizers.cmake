# Compiler flags for the sanitizer builds (GEOFLOW_SANITIZE) and the libFuzzer build (GEOFLOW_FUZZ).
# They apply to every geoflow target; the Debian libraries stay uninstrumented.
if(GEOFLOW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GEOFLOW_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  if(GEOFLOW_SANITIZE STREQUAL "")
    set(GEOFLOW_SANITIZE "address,undefined")
  endif()
endif()

if(NOT GEOFLOW_SANITIZE STREQUAL "")
  set(_sanitize_flags -fsanitize=${GEOFLOW_SANITIZE} -fno-omit-frame-pointer -g)
  if(GEOFLOW_SANITIZE MATCHES "undefined")
    # A UBSan report fails the test instead of printing and carrying on.
    list(APPEND _sanitize_flags -fno-sanitize-recover=undefined)
  endif()
  # Coverage instrumentation for libFuzzer; the fuzz targets add -fsanitize=fuzzer at link time.
  if(GEOFLOW_FUZZ)
    list(APPEND _sanitize_flags -fsanitize=fuzzer-no-link)
  endif()
  add_compile_options(${_sanitize_flags})
  add_link_options(-fsanitize=${GEOFLOW_SANITIZE})
endif()
