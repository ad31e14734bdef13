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
  cmd_nn_info.cpp
  cmd_bench.cpp
  bench_nn_layers.cpp
  eval_sensor.cpp
  missed_dots.cpp
  eval_registration.cpp
  cdf_plot.cpp
  bar_chart.cpp
  registration_methods.cpp
  registration_icp.cpp
  registration_drnet.cpp
  opencv_stereo.cpp
)
target_include_directories(sparseface_apps PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_apps
  PUBLIC sparseface_synth sparseface_io sparseface_capture sparseface_nn sparseface_pipeline CLI11::CLI11
  PRIVATE sparseface_warnings nlohmann_json::nlohmann_json Threads::Threads sparseface_opencv_stereo)

# The default DRNet model is the one committed in this source tree (models/).
set_source_files_properties(registration_methods.cpp PROPERTIES
  COMPILE_DEFINITIONS "SPARSEFACE_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")

add_executable(sparseface main.cpp)
target_compile_definitions(sparseface PRIVATE SPARSEFACE_VERSION="${PROJECT_VERSION}")
target_link_libraries(sparseface PRIVATE sparseface_apps sparseface_warnings)

# Open3D's ICP joins the registration evaluation when baselines/open3d was built.
if(TARGET sparseface_baselines)
  target_sources(sparseface_apps PRIVATE registration_open3d.cpp)
  target_link_libraries(sparseface_apps PRIVATE sparseface_baselines)
endif()

# oneDNN's int8 executor joins sparseface bench nn when baselines/onednn was built.
if(TARGET sparseface_onednn)
  target_link_libraries(sparseface_apps PRIVATE sparseface_onednn)
endif()
