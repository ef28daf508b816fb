cmake_minimum_required(VERSION 3.16)
project(dlivo VERSION 0.1.0 DESCRIPTION "Dynamic-aware LiDAR-inertial-visual odometry" LANGUAGES CXX)

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(DLIVO_TOP_LEVEL ON)
else()
  set(DLIVO_TOP_LEVEL OFF)
endif()

option(DLIVO_BUILD_TESTS "Build the doctest suites" ${DLIVO_TOP_LEVEL})
option(DLIVO_BUILD_EXAMPLES "Build dlivo_run, dlivo_sim, dlivo_eval and the examples" ${DLIVO_TOP_LEVEL})
option(DLIVO_BUILD_BENCH "Build the benchmarks (needs Google Benchmark)" ${DLIVO_TOP_LEVEL})
option(DLIVO_WARNINGS_AS_ERRORS "Build our own targets with -Werror" ${DLIVO_TOP_LEVEL})
option(DLIVO_WITH_OPENCV "Use OpenCV for image decoding when it is found" ON)
option(DLIVO_WITH_ROSBAG "Read ROS1 bags when Debian's rosbag_storage is found" ON)
set(DLIVO_SANITIZE "" CACHE STRING "Sanitizers for our own targets, e.g. address,undefined")
set(DLIVO_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Optional folder of shared reference data used by some tests (skipped when absent)")

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(dlivoCompileOptions)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nanoflann REQUIRED)

# --- the core: header-only, Eigen + nanoflann only -------------------------------------------
add_library(dlivo INTERFACE)
add_library(dlivo::dlivo ALIAS dlivo)
target_include_directories(dlivo INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dlivo INTERFACE Eigen3::Eigen nanoflann::nanoflann)
target_compile_features(dlivo INTERFACE cxx_std_17)

# --- the file-format back-ends of the tools: yaml-cpp, libpng, libjpeg ------------------------
find_package(yaml-cpp QUIET)
find_package(PNG QUIET)
find_package(JPEG QUIET)
if(yaml-cpp_FOUND AND PNG_FOUND AND JPEG_FOUND)
  add_library(dlivo_io INTERFACE)
  add_library(dlivo::io ALIAS dlivo_io)
  target_link_libraries(dlivo_io INTERFACE dlivo yaml-cpp PNG::PNG JPEG::JPEG)
  # libdeflate (optional): PNG decoding in about half the time (io/detail/png_fast.hpp).
  find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h)
  find_library(LIBDEFLATE_LIBRARY deflate)
  if(LIBDEFLATE_INCLUDE_DIR AND LIBDEFLATE_LIBRARY)
    target_include_directories(dlivo_io INTERFACE ${LIBDEFLATE_INCLUDE_DIR})
    target_link_libraries(dlivo_io INTERFACE ${LIBDEFLATE_LIBRARY})
    target_compile_definitions(dlivo_io INTERFACE DLIVO_WITH_LIBDEFLATE)
    message(STATUS "dlivo: libdeflate found, PNG decoding takes its fast path")
  else()
    message(STATUS "dlivo: libdeflate not found, PNG decoding through libpng alone")
  endif()
  set(DLIVO_HAVE_IO ON)
else()
  set(DLIVO_HAVE_IO OFF)
  message(STATUS "dlivo: yaml-cpp, libpng or libjpeg missing; tools and their tests are skipped")
endif()
include(dlivoRosbag)  # ROS1 bags (dlivo::rosbag) when libbz2 and libroslz4 are found

if(DLIVO_TOP_LEVEL)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
endif()

if(DLIVO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DLIVO_BUILD_EXAMPLES AND DLIVO_HAVE_IO)
  add_subdirectory(examples)
endif()
if(DLIVO_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# --- install and package config ---------------------------------------------------------------
include(CMakePackageConfigHelpers)
install(DIRECTORY include/dlivo DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY single_include/dlivo DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dlivo_single)
install(TARGETS dlivo EXPORT dlivoTargets)
install(EXPORT dlivoTargets NAMESPACE dlivo:: DESTINATION ${CMAKE_INSTALL_DATADIR}/dlivo/cmake)
if(DLIVO_HAVE_IO)
  install(TARGETS dlivo_io EXPORT dlivoIoTargets)
  install(EXPORT dlivoIoTargets NAMESPACE dlivo:: DESTINATION ${CMAKE_INSTALL_DATADIR}/dlivo/cmake)
endif()
configure_package_config_file(cmake/dlivoConfig.cmake.in "${PROJECT_BINARY_DIR}/dlivoConfig.cmake"
                              INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/dlivo/cmake)
# Header-only: the package fits any architecture.
write_basic_package_version_file("${PROJECT_BINARY_DIR}/dlivoConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES "${PROJECT_BINARY_DIR}/dlivoConfig.cmake" "${PROJECT_BINARY_DIR}/dlivoConfigVersion.cmake"
        DESTINATION ${CMAKE_INSTALL_DATADIR}/dlivo/cmake)
