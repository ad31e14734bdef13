# Capture: sensor sources, the simulated structured-light module (sim/) and
# the speckle decoder (decode/).
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

file(GLOB capture_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/decode/*.cpp)
add_library(sparseface_capture ${capture_sources})
target_include_directories(sparseface_capture PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_capture
  PUBLIC sparseface_synth sparseface_io
  PRIVATE sparseface_warnings PkgConfig::TOMLPP)
