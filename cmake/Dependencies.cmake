# Third-party packages, all from Debian (see ../shared/DEPENDENCIES.md).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d video calib3d)
find_package(Ceres REQUIRED)
find_package(opengv REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(TBB QUIET)
find_package(GTest REQUIRED)
find_package(benchmark QUIET)

# Debian's Ceres target points at the static archive; every test binary would embed it.
# Link the shared library instead when it is there: faster links, smaller binaries.
find_library(GEOFLOW_CERES_SHARED NAMES libceres.so.3 libceres.so)
if(GEOFLOW_CERES_SHARED AND TARGET Ceres::ceres)
  set_target_properties(Ceres::ceres PROPERTIES IMPORTED_LOCATION "${GEOFLOW_CERES_SHARED}")
  get_target_property(_ceres_cfgs Ceres::ceres IMPORTED_CONFIGURATIONS)
  foreach(_cfg IN LISTS _ceres_cfgs)
    set_target_properties(Ceres::ceres PROPERTIES IMPORTED_LOCATION_${_cfg} "${GEOFLOW_CERES_SHARED}")
  endforeach()
endif()

# yaml-cpp 0.7 on Debian exports the plain `yaml-cpp` target.
if(TARGET yaml-cpp::yaml-cpp)
  set(GEOFLOW_YAML_TARGET yaml-cpp::yaml-cpp)
else()
  set(GEOFLOW_YAML_TARGET yaml-cpp)
endif()
