# nn: the int8 runtime. Two blocks kept apart: the kernels (nn/kernels/, this
# block) and the graph runtime (model files, executors, quantisation).

# --- int8 kernels (branch nn-kernels) ---
add_subdirectory(kernels)
# --- end int8 kernels ---

# --- graph runtime (branch nn-runtime) ---
add_library(sparseface_nn
  model.cpp
  model_file.cpp
  arena_plan.cpp
  fp32/gemm_f32.cpp
  fp32/layers_f32.cpp
  network.cpp
  int8_network.cpp
  quantize.cpp
)
target_include_directories(sparseface_nn PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_nn
  PUBLIC sparseface_common sparseface_nn_kernels
  PRIVATE sparseface_warnings ZLIB::ZLIB)
# The fp32 GEMM wants fused multiply-adds where the target has them, whatever
# the compiler's default; the fp32 path is a reference to 1e-4, not bits.
set_source_files_properties(fp32/gemm_f32.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=fast")
# --- end graph runtime ---
