# The command-line tools: one library of subcommands (so tests can call
# them) and the `sparseface` executable.
add_library(sparseface_apps
  options.cpp
  previews.cpp
  cmd_gen.cpp
  cmd_demo.cpp
  cmd_eval.cpp
  cmd_record.cpp
  cmd_nn.cpp
  cmd_bench.cpp
  eval_sensor.cpp
  opencv_stereo.cpp
)
target_include_directories(sparseface_apps PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_apps
  PUBLIC sparseface_synth sparseface_io sparseface_capture sparseface_nn CLI11::CLI11
  PRIVATE sparseface_warnings nlohmann_json::nlohmann_json Threads::Threads sparseface_opencv_stereo)

add_executable(sparseface main.cpp)
target_compile_definitions(sparseface PRIVATE SPARSEFACE_VERSION="${PROJECT_VERSION}")
target_link_libraries(sparseface PRIVATE sparseface_apps sparseface_warnings)
