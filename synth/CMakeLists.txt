# synth/: the face model, the protocol's generator, scans and data sets. Lab
# only: the decoder, the runtime and the pipeline never link it.
add_library(sparseface_synth
  face_model.cpp
  expressions.cpp
  face.cpp
  render.cpp
  sparse.cpp
  poses.cpp
  occluders.cpp
  synthesizer.cpp
  registration_sets.cpp
  recognition_sets.cpp
  canonical_face.cpp
  unlock_sets.cpp
)
target_include_directories(sparseface_synth PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(sparseface_synth PRIVATE
  SPARSEFACE_DEFAULT_FACEMODEL="${SPARSEFACE_DEFAULT_FACEMODEL}")
target_link_libraries(sparseface_synth
  PUBLIC sparseface_geometry sparseface_io
  PRIVATE sparseface_warnings nlohmann_json::nlohmann_json PkgConfig::SODIUM)
