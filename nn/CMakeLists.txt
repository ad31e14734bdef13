# nn: the graph runtime (model files, fp32 and int8 executors, quantisation).
# The int8 kernels have their own block (nn/kernels/); keep the two apart.
add_library(sparseface_nn
  model.cpp
  model_file.cpp
)
target_include_directories(sparseface_nn PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_nn
  PUBLIC sparseface_common
  PRIVATE sparseface_warnings ZLIB::ZLIB)
