cmake_minimum_required(VERSION 3.25)
project(sparseface VERSION 0.1.0 LANGUAGES C CXX)

# Top level of the design card (../shared/DESIGN.md). Each component is a
# folder with its own CMakeLists.txt; a component joins the build when its
# folder has one, so later parts (capture, nn, pipeline, ipc, config) slot in
# without touching the rest.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SPARSEFACE_WERROR "Treat warnings as errors (on in CI)" OFF)
option(SPARSEFACE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SPARSEFACE_PYTHON "Build the Python bindings (pybind11)" ON)
option(SPARSEFACE_BENCH "Build the benchmarks (Google Benchmark)" ON)
set(SPARSEFACE_SKIP_COMPONENTS "" CACHE STRING "Components to leave out of the build (a ;-list, for partial builds)")

include(cmake/warnings.cmake)
include(cmake/sanitizers.cmake)
include(cmake/layers.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)
include(cmake/opencv.cmake)

enable_testing()
find_package(GTest REQUIRED)

# Where the face model lives unless --facemodel or SPARSEFACE_FACEMODEL says
# otherwise: ../shared/facemodel next to the checkout.
get_filename_component(SPARSEFACE_DEFAULT_FACEMODEL "${CMAKE_SOURCE_DIR}/../shared/facemodel" ABSOLUTE)

foreach(component common frames geometry io synth capture nn pipeline ipc config baselines eval apps python bench tests)
  if(EXISTS "${CMAKE_SOURCE_DIR}/${component}/CMakeLists.txt")
    if(component IN_LIST SPARSEFACE_SKIP_COMPONENTS)
      continue()
    endif()
    if(component STREQUAL "python" AND NOT SPARSEFACE_PYTHON)
      continue()
    endif()
    if(component STREQUAL "bench" AND NOT SPARSEFACE_BENCH)
      continue()
    endif()
    if(component MATCHES "^(eval|apps)$" AND NOT TARGET sparseface_opencv_imgproc)
      continue()
    endif()
    add_subdirectory(${component})
  endif()
endforeach()

# Device libraries link nothing of the lab (cmake/layers.cmake).
sparseface_check_layers()

# The include rule of the layers, as a test.
add_test(NAME layers COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/check_layers.py --root ${CMAKE_SOURCE_DIR})
