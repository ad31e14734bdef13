find_package(benchmark REQUIRED)

# Synthesis and map-making costs (issue: foundation). One core: the
# benchmarks are single-threaded; run them with taskset -c 0 for stable figures.
add_executable(synth_bench synth_bench.cpp)
target_link_libraries(synth_bench PRIVATE sparseface_synth sparseface_warnings benchmark::benchmark)
target_compile_definitions(synth_bench PRIVATE SPARSEFACE_DEFAULT_FACEMODEL="${SPARSEFACE_DEFAULT_FACEMODEL}")

# Speckle decoding (capture/decode) of a simulated frame.
add_executable(capture_bench capture_bench.cpp)
# BM_LocalSurfaceFit's x86-64-v3 clone compiled as the decoder's (capture/CMakeLists.txt): no FMA contraction.
set_source_files_properties(capture_bench.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-Wno-psabi")
target_include_directories(capture_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(capture_bench PRIVATE sparseface_capture_sim sparseface_warnings benchmark::benchmark)

# Whole networks on the nn runtime (issue 3): fp32 and int8 per kernel path.
if(TARGET sparseface_nn)
  add_executable(nn_bench nn_bench.cpp)
  target_include_directories(nn_bench PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(nn_bench PRIVATE sparseface_nn sparseface_warnings benchmark::benchmark)
endif()

# int8 convolution kernels (nn/kernels) on ResNet-18's layer shapes, as GMAC/s
# and as a share of the measured dot-product peak; see bench/README.md.
if(TARGET sparseface_nn_kernels)
  add_executable(nn_kernels_bench nn_kernels_bench.cpp)
  target_link_libraries(nn_kernels_bench PRIVATE sparseface_nn_kernels sparseface_warnings benchmark::benchmark)
  # oneDNN's int8 convolution as the reference (Debian libdnnl-dev), if present.
  # Found by hand: Debian's dnnl-config.cmake insists on OpenCL (its GPU
  # runtime), which the CPU path never uses.
  find_library(SPARSEFACE_DNNL_LIBRARY dnnl)
  find_path(SPARSEFACE_DNNL_INCLUDE_DIR oneapi/dnnl/dnnl.hpp)
  if(SPARSEFACE_DNNL_LIBRARY AND SPARSEFACE_DNNL_INCLUDE_DIR)
    target_include_directories(nn_kernels_bench SYSTEM PRIVATE ${SPARSEFACE_DNNL_INCLUDE_DIR})
    target_link_libraries(nn_kernels_bench PRIVATE ${SPARSEFACE_DNNL_LIBRARY})
    target_compile_definitions(nn_kernels_bench PRIVATE SPARSEFACE_HAVE_DNNL)
  endif()
endif()

# ICP (geometry/icp.h): target preparation, per-iteration cost, the protocol baseline.
add_executable(icp_bench icp_bench.cpp)
target_link_libraries(icp_bench PRIVATE sparseface_synth sparseface_warnings benchmark::benchmark)
target_compile_definitions(icp_bench PRIVATE SPARSEFACE_DEFAULT_FACEMODEL="${SPARSEFACE_DEFAULT_FACEMODEL}")

# Registration per frame and per burst (pipeline/): DRNet passes, ICP
# refinement, quality check, fusion; the budget is DESIGN.md's 1.5 ms a frame.
add_executable(registration_bench registration_bench.cpp)
target_link_libraries(registration_bench PRIVATE sparseface_pipeline sparseface_synth sparseface_warnings
  benchmark::benchmark)
target_compile_definitions(registration_bench PRIVATE SPARSEFACE_DEFAULT_FACEMODEL="${SPARSEFACE_DEFAULT_FACEMODEL}"
  SPARSEFACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(recognition_bench recognition_bench.cpp)
target_link_libraries(recognition_bench PRIVATE sparseface_pipeline sparseface_synth sparseface_io sparseface_warnings
  benchmark::benchmark)
target_compile_definitions(recognition_bench PRIVATE SPARSEFACE_DEFAULT_FACEMODEL="${SPARSEFACE_DEFAULT_FACEMODEL}"
  SPARSEFACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
