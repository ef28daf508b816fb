# The libFuzzer targets of dlivo's readers: a project of its own, built with clang
# (scripts/fuzz.sh), not part of the doctest suites. Every fuzz_<name>.cpp becomes the
# executable fuzz_<name>; its seed corpus is corpus/<name>/.
cmake_minimum_required(VERSION 3.16)
project(dlivo_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "dlivo_fuzz needs clang (libFuzzer): configure with "
                      "-DCMAKE_CXX_COMPILER=clang++, or use scripts/fuzz.sh")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
# With libdeflate the image target also fuzzes PNG's fast path, against libpng.
find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h)
find_library(LIBDEFLATE_LIBRARY deflate)

set(DLIVO_INCLUDE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../../include")
# libFuzzer drives the inputs; ASan and UBSan turn memory errors and undefined behaviour into
# crashes (no recovery, so a finding always stops the run and saves the input).
set(DLIVO_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
                     -fno-omit-frame-pointer)

file(GLOB fuzz_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp")
foreach(source IN LISTS fuzz_sources)
  get_filename_component(name "${source}" NAME_WE)
  # The bag target needs the bag reader's chunk decompressors (libbz2, libroslz4).
  if(name STREQUAL "fuzz_rosbag")
    find_package(BZip2 QUIET)
    find_path(DLIVO_ROSLZ4_INCLUDE_DIR roslz4/lz4s.h)
    find_library(DLIVO_ROSLZ4_LIBRARY roslz4)
    if(NOT EXISTS "${DLIVO_INCLUDE_DIR}/dlivo/io/rosbag.hpp" OR NOT BZip2_FOUND
       OR NOT DLIVO_ROSLZ4_INCLUDE_DIR OR NOT DLIVO_ROSLZ4_LIBRARY)
      message(STATUS "dlivo_fuzz: no bag reader, libbz2 or libroslz4: skipping ${name}")
      continue()
    endif()
  endif()
  add_executable(${name} "${source}")
  target_compile_features(${name} PRIVATE cxx_std_17)
  target_include_directories(${name} PRIVATE "${DLIVO_INCLUDE_DIR}")
  target_link_libraries(${name} PRIVATE Eigen3::Eigen yaml-cpp PNG::PNG JPEG::JPEG)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wpedantic -Werror ${DLIVO_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE ${DLIVO_FUZZ_FLAGS})
  if(name STREQUAL "fuzz_image" AND LIBDEFLATE_INCLUDE_DIR AND LIBDEFLATE_LIBRARY)
    target_include_directories(${name} SYSTEM PRIVATE "${LIBDEFLATE_INCLUDE_DIR}")
    target_link_libraries(${name} PRIVATE "${LIBDEFLATE_LIBRARY}")
    target_compile_definitions(${name} PRIVATE DLIVO_WITH_LIBDEFLATE)
  endif()
  if(name STREQUAL "fuzz_rosbag")
    target_include_directories(${name} SYSTEM PRIVATE "${DLIVO_ROSLZ4_INCLUDE_DIR}")
    target_link_libraries(${name} PRIVATE BZip2::BZip2 "${DLIVO_ROSLZ4_LIBRARY}")
  endif()
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
endforeach()
