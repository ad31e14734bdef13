find_package(benchmark REQUIRED)

# Synthesis and map-making costs (issue: foundation). One core: the
# benchmarks are single-threaded; run them with taskset -c 0 for stable figures.
add_executable(synth_bench synth_bench.cpp)
target_link_libraries(synth_bench PRIVATE sparseface_synth sparseface_warnings benchmark::benchmark)
target_compile_definitions(synth_bench PRIVATE SPARSEFACE_DEFAULT_FACEMODEL="${SPARSEFACE_DEFAULT_FACEMODEL}")

# Speckle decoding (capture/decode) of a simulated frame.
add_executable(capture_bench capture_bench.cpp)
target_link_libraries(capture_bench PRIVATE sparseface_capture sparseface_warnings benchmark::benchmark)

# Whole networks on the nn runtime (issue 3): fp32 and int8 per kernel path.
if(TARGET sparseface_nn)
  add_executable(nn_bench nn_bench.cpp)
  target_include_directories(nn_bench PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(nn_bench PRIVATE sparseface_nn sparseface_warnings benchmark::benchmark)
endif()
