# frames/: the fixed-capacity types that cross process boundaries (IrFrame,
# SparseFrame). Above common/ only, so that every layer may use them.
add_library(sparseface_frames ir_frame.cpp sparse_frame.cpp)
target_include_directories(sparseface_frames PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_frames PUBLIC sparseface_common PRIVATE sparseface_warnings)
