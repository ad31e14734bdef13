# capture/: sensor sources, IR recordings and the speckle decoder (decode/),
# the device's library: it links no synthesis and no evaluation code.
# capture/sim/, the simulated structured-light module, is its own library
# (lab only: it renders the synthesiser's faces).
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

file(GLOB capture_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/decode/*.cpp)
add_library(sparseface_capture ${capture_sources})
# The decoder's hot functions are built twice, for x86-64-v3 and the baseline
# (common/target_clones.h). Without this GCC would fuse a * b + c into FMA in
# the v3 clone only, and the decoded points (and every threshold decision on
# them) would differ in their last bits between CPUs with and without AVX2:
# one frame must decode to the same bytes on every x86-64 machine.
set_source_files_properties(decode/dot_detector.cpp decode/speckle_decoder.cpp
  PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# The detector measures eight candidates at a time in 256-bit GCC vectors;
# the baseline clone passes them between inlined helpers, which -Wpsabi
# notes as an ABI change that no caller outside the file can see. Nothing
# there reads errno, so sqrt need not set it (and vectorises).
set_source_files_properties(decode/dot_detector.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-Wno-psabi;-fno-math-errno")
target_include_directories(sparseface_capture PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_capture
  PUBLIC sparseface_frames sparseface_io sparseface_common
  PRIVATE sparseface_warnings PkgConfig::TOMLPP)

if(TARGET sparseface_synth)
  file(GLOB capture_sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
  add_library(sparseface_capture_sim ${capture_sim_sources})
  target_include_directories(sparseface_capture_sim PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(sparseface_capture_sim
    PUBLIC sparseface_capture sparseface_synth
    PRIVATE sparseface_warnings)
endif()
