# pipeline/: the stages after capture (DESIGN.md): registration of a burst
# to its reference, fusion and denoising, and their quality checks.
add_library(sparseface_pipeline
  drnet_registration.cpp
  fusion.cpp
  burst_registration.cpp
  nn_inference_network.cpp
  frame_registration.cpp
  registration_quality.cpp
  face_alignment.cpp
  recognition_map.cpp
  canonical_map.cpp
  face_recognizer.cpp
)
target_include_directories(sparseface_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_pipeline
  PUBLIC sparseface_common sparseface_frames sparseface_geometry sparseface_nn Eigen3::Eigen
  PRIVATE sparseface_warnings)
