# nn: the int8 runtime. Two blocks kept apart: the kernels (nn/kernels/, this
# block) and the graph runtime (model files, executors, quantisation).

# --- int8 kernels (branch nn-kernels) ---
add_subdirectory(kernels)
# --- end int8 kernels ---
