# oneDNN's int8 path running our whole networks (issue 3's reference), behind
# a header that shows no oneDNN type (so only this library compiles against
# it). Debian's libdnnl is built on OpenMP: linking OpenMP here gives
# omp_set_num_threads, with which it runs one thread.
add_library(sparseface_onednn onednn_network.cpp onednn_threads.cpp)
target_include_directories(sparseface_onednn PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(sparseface_onednn SYSTEM PRIVATE ${SPARSEFACE_DNNL_INCLUDE_DIR})
target_link_libraries(sparseface_onednn
  PUBLIC sparseface_nn
  PRIVATE ${SPARSEFACE_DNNL_LIBRARY} OpenMP::OpenMP_CXX sparseface_warnings)
target_compile_definitions(sparseface_onednn PUBLIC SPARSEFACE_HAVE_ONEDNN=1)
