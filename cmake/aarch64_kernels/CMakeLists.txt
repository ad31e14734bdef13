# The int8 kernels and their tests alone, for a cross build (the full
# project's dependencies have no aarch64 packages installed here).
#   cmake -S cmake/aarch64_kernels -B build/aarch64 -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64.cmake
# GoogleTest is built from Debian's own source package (/usr/src/googletest,
# from libgtest-dev), not vendored.
cmake_minimum_required(VERSION 3.25)
project(sparseface_nn_kernels_cross LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
get_filename_component(root "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
option(SPARSEFACE_WERROR "Treat warnings as errors" ON)
include(${root}/cmake/warnings.cmake)

add_library(sparseface_common ${root}/common/result.cpp)
target_include_directories(sparseface_common PUBLIC ${root})
target_link_libraries(sparseface_common PRIVATE sparseface_warnings)
add_subdirectory(${root}/nn/kernels nn_kernels)

set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
add_subdirectory(/usr/src/googletest googletest EXCLUDE_FROM_ALL)

file(GLOB sources CONFIGURE_DEPENDS ${root}/tests/nn/kernels/*_test.cpp)
add_executable(nn_kernels_tests ${sources})
target_include_directories(nn_kernels_tests PRIVATE ${root})
target_link_libraries(nn_kernels_tests PRIVATE sparseface_nn_kernels sparseface_warnings GTest::gtest_main)
# Static: qemu-aarch64 then needs no target sysroot at run time.
target_link_options(nn_kernels_tests PRIVATE -static)
