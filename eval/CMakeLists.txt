# eval/: the lab's library. The protocol harnesses (eval registration,
# eval sensor), the registration methods they compare, benchmark helpers,
# statistics, plots and previews: what the CLI, the tests and the benchmarks
# share. Never linked into device code.
add_library(sparseface_eval
  progress.cpp
  previews.cpp
  eval_sensor.cpp
  missed_dots.cpp
  eval_registration.cpp
  registration_methods.cpp
  registration_icp.cpp
  registration_drnet.cpp
  bench_nn_layers.cpp
  plot.cpp
  recognition_metrics.cpp
  nn_bench.cpp
  recognition_inputs.cpp
  eval_recognition.cpp
  eval_unlock.cpp
)
target_include_directories(sparseface_eval PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_eval
  PUBLIC sparseface_synth sparseface_io sparseface_capture sparseface_capture_sim sparseface_nn sparseface_pipeline
  PRIVATE sparseface_warnings nlohmann_json::nlohmann_json Threads::Threads sparseface_opencv_imgproc)

# The default DRNet model is the one committed in this source tree (models/).
set_source_files_properties(registration_methods.cpp recognition_inputs.cpp eval_recognition.cpp eval_unlock.cpp PROPERTIES
  COMPILE_DEFINITIONS "SPARSEFACE_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")

# The optional baselines join when they were built (baselines/).
if(TARGET sparseface_open3d)
  target_sources(sparseface_eval PRIVATE registration_open3d.cpp)
  target_link_libraries(sparseface_eval PRIVATE sparseface_open3d)
endif()
if(TARGET sparseface_opencv_stereo)
  target_link_libraries(sparseface_eval PRIVATE sparseface_opencv_stereo)
endif()
if(TARGET sparseface_onednn)
  target_link_libraries(sparseface_eval PUBLIC sparseface_onednn)
endif()
