# sparseface_nn_kernels: the int8 SIMD kernels, one folder per instruction set.
# The library itself builds for baseline x86-64 (or armv8-a); each ISA's files
# get their own -m flags, and isa.cpp decides at run time which may run.
add_library(sparseface_nn_kernels
  isa.cpp
  requant.cpp
  conv.cpp
  elementwise.cpp
  peak.cpp
  scalar/conv_scalar.cpp
  scalar/elementwise_scalar.cpp
)
# The repository root, so that headers are "nn/kernels/..." here and in the
# standalone aarch64 build (cmake/aarch64_kernels).
get_filename_component(SPARSEFACE_NN_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
target_include_directories(sparseface_nn_kernels PUBLIC ${SPARSEFACE_NN_ROOT})
target_link_libraries(sparseface_nn_kernels PUBLIC sparseface_common PRIVATE sparseface_warnings)

# sparseface_nn_isa(<NAME> <flags> <sources...>): adds an ISA's sources with
# their flags and the SPARSEFACE_NN_HAVE_<NAME> definition the dispatchers test.
function(sparseface_nn_isa name flags)
  set(sources ${ARGN})
  target_sources(sparseface_nn_kernels PRIVATE ${sources})
  set_source_files_properties(${sources} PROPERTIES COMPILE_OPTIONS "${flags}")
  target_compile_definitions(sparseface_nn_kernels PRIVATE SPARSEFACE_NN_HAVE_${name})
endfunction()

if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(SPARSEFACE_NN_AVX512_FILES)
  file(GLOB SPARSEFACE_NN_AVX512_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/avx512_vnni/*.cpp)
  if(SPARSEFACE_NN_AVX512_FILES)
    # GCC 12's own avx512fintrin.h trips -Wmaybe-uninitialized (its
    # _mm512_undefined_* placeholders), a false positive in every file using it
    # (-Wuninitialized too, where a function taking zmm arguments stays out of
    # line: the fused add's epilogue).
    sparseface_nn_isa(AVX512_VNNI "-mavx512f;-mavx512bw;-mavx512vl;-mavx512vnni;-Wno-maybe-uninitialized;-Wno-uninitialized"
                      ${SPARSEFACE_NN_AVX512_FILES})
  endif()
  # avx2/: what both ymm paths share (the residual add, requantisation, the
  # float input's quantisation), built with plain AVX2 so that CPUs without
  # AVX-VNNI may run it. GCC 12 fuses a*b + c into an FMA even in ISO C++
  # mode; the quantisation must round as its scalar definition does.
  file(GLOB SPARSEFACE_NN_AVX2_SHARED_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/avx2/*.cpp)
  if(SPARSEFACE_NN_AVX2_SHARED_FILES)
    sparseface_nn_isa(AVX2 "-mavx2;-mfma;-ffp-contract=off" ${SPARSEFACE_NN_AVX2_SHARED_FILES})
  endif()
  # avx2_madd/: the dot products as vpmaddwd (Zen 2/3, Intel before Ice Lake).
  # Never -mavxvnni here: this path is for the CPUs that lack it.
  file(GLOB SPARSEFACE_NN_AVX2_MADD_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/avx2_madd/*.cpp)
  if(SPARSEFACE_NN_AVX2_MADD_FILES)
    sparseface_nn_isa(AVX2_MADD "-mavx2;-mfma" ${SPARSEFACE_NN_AVX2_MADD_FILES})
  endif()
  file(GLOB SPARSEFACE_NN_AVX2_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/avx2_vnni/*.cpp)
  if(SPARSEFACE_NN_AVX2_FILES)
    sparseface_nn_isa(AVX2_VNNI "-mavx2;-mfma;-mavxvnni" ${SPARSEFACE_NN_AVX2_FILES})
  endif()
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64|arm64")
  file(GLOB SPARSEFACE_NN_NEON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/neon_dot/*.cpp)
  if(SPARSEFACE_NN_NEON_FILES)
    sparseface_nn_isa(NEON_DOT "-march=armv8.2-a+dotprod" ${SPARSEFACE_NN_NEON_FILES})
  endif()
endif()
