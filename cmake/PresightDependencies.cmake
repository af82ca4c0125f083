# Every third-party dependency of presight, found once. Each comes from a Debian package that
# scripts/setup.sh installs; docs/architecture.md says why each was chosen.
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Only the OpenCV modules presight uses are linked (never videoio: its codecs are GPL).
set(PRESIGHT_OPENCV_COMPONENTS core imgproc imgcodecs calib3d quality)
find_package(OpenCV 4.6 REQUIRED COMPONENTS ${PRESIGHT_OPENCV_COMPONENTS})
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(JPEG REQUIRED)  # libjpeg-turbo: JPEG with full-resolution colour (image/image_io.h)
find_package(PkgConfig REQUIRED)
pkg_check_modules(epoxy REQUIRED IMPORTED_TARGET epoxy)
# Windows for the operator's display (the same OpenGL code path as headless EGL).
find_package(glfw3 3.3 REQUIRED)
# Ground-truth ray tracing of the simulated work cell.
find_package(embree 3.13 REQUIRED)
# Meshes in (OBJ, PLY, STL, glTF).
find_package(assimp 5 REQUIRED)
# Nonlinear least squares (calibration refinement).
find_package(Ceres 2 REQUIRED)
# DDS transport (C API; idlc_generate turns IDL into C types; CycloneDDS::ddsc).
find_package(CycloneDDS 0.10 REQUIRED)
if(PRESIGHT_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(PRESIGHT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# OpenCV's imported targets carry their include folder; make it a system include so that its
# headers never trip presight's warnings-as-errors.
foreach(component IN LISTS PRESIGHT_OPENCV_COMPONENTS)
  if(TARGET opencv_${component})
    get_target_property(_inc opencv_${component} INTERFACE_INCLUDE_DIRECTORIES)
    if(_inc)
      set_property(TARGET opencv_${component} APPEND PROPERTY INTERFACE_SYSTEM_INCLUDE_DIRECTORIES ${_inc})
    endif()
  endif()
endforeach()

# orocos-kdl's package gives a bare library name; wrap it in an imported target presight_kdl::kdl.
find_package(orocos_kdl 1.5 REQUIRED)
if(NOT TARGET presight_kdl::kdl)
  find_library(PRESIGHT_KDL_LIBRARY NAMES orocos-kdl REQUIRED)
  add_library(presight_kdl::kdl UNKNOWN IMPORTED)
  set_target_properties(presight_kdl::kdl PROPERTIES IMPORTED_LOCATION ${PRESIGHT_KDL_LIBRARY})
  target_include_directories(presight_kdl::kdl SYSTEM INTERFACE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(presight_kdl::kdl INTERFACE Eigen3::Eigen)
endif()
