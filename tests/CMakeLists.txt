include(GoogleTest)

# sparseface_test(<name> SOURCES <files> LIBS <targets>): one GoogleTest
# binary, its cases registered with CTest one by one.
function(sparseface_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} sparseface_warnings GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SPARSEFACE_DEFAULT_FACEMODEL="${SPARSEFACE_DEFAULT_FACEMODEL}"
    SPARSEFACE_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# One test binary per component: tests/<component>/*_test.cpp, linked to
# that component's library.
foreach(component common frames geometry io synth capture nn pipeline eval apps)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/*_test.cpp)
  if(sources AND TARGET sparseface_${component})
    sparseface_test(${component}_tests SOURCES ${sources} LIBS sparseface_${component})
  endif()
endforeach()
# The simulator's tests (tests/capture/sim_*, decoded pairs) and the
# decoder's tests on simulated frames need capture/sim.
if(TARGET capture_tests)
  target_link_libraries(capture_tests PRIVATE sparseface_capture_sim)
endif()
# Open3D's ICP against ours on the protocol's synthetic pairs.
file(GLOB open3d_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/baselines/*_test.cpp)
if(open3d_sources AND TARGET sparseface_open3d)
  sparseface_test(baselines_tests SOURCES ${open3d_sources} LIBS sparseface_open3d sparseface_synth)
endif()
# The int8 kernels' tests (tests/nn/kernels/): their own binary, linked to the
# kernels alone and needing no face model, so that it also cross-builds for
# aarch64 and runs under qemu (scripts/test_aarch64.sh).
file(GLOB nn_kernel_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/nn/kernels/*_test.cpp)
if(nn_kernel_sources AND TARGET sparseface_nn_kernels)
  sparseface_test(nn_kernels_tests SOURCES ${nn_kernel_sources} LIBS sparseface_nn_kernels)
endif()
# oneDNN's int8 executor against ours (baselines/onednn): its own binary,
# built only when libdnnl was found; it reads the shipped DRNet from models/.
file(GLOB onednn_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/baselines/onednn/*_test.cpp)
if(onednn_sources AND TARGET sparseface_onednn)
  sparseface_test(onednn_tests SOURCES ${onednn_sources} LIBS sparseface_onednn)
  target_compile_definitions(onednn_tests PRIVATE SPARSEFACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
# The io tests read back PNG and damage files with libpng and zlib themselves.
if(TARGET io_tests)
  target_link_libraries(io_tests PRIVATE PNG::PNG ZLIB::ZLIB)
endif()
# The eval tests read the committed DRNet (models/) and write PNGs they read back.
if(TARGET eval_tests)
  target_compile_definitions(eval_tests PRIVATE SPARSEFACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(eval_tests PRIVATE nlohmann_json::nlohmann_json PNG::PNG)
  add_dependencies(eval_tests sparseface)
  target_compile_definitions(eval_tests PRIVATE SPARSEFACE_EXE="$<TARGET_FILE:sparseface>")
endif()
# The apps tests run the sparseface executable as a separate process.
if(TARGET apps_tests)
  add_dependencies(apps_tests sparseface)
  target_compile_definitions(apps_tests PRIVATE SPARSEFACE_EXE="$<TARGET_FILE:sparseface>")
  target_link_libraries(apps_tests PRIVATE nlohmann_json::nlohmann_json)
endif()
# The pipeline tests make their bursts with the synthesiser (ground truth).
# The DRNet model tests read the committed model from models/.
if(TARGET pipeline_tests)
  target_link_libraries(pipeline_tests PRIVATE sparseface_synth)
  target_compile_definitions(pipeline_tests PRIVATE SPARSEFACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
# The ICP tests register the protocol's synthetic pairs against their truth.
if(TARGET geometry_tests)
  target_link_libraries(geometry_tests PRIVATE sparseface_synth)
endif()
# The nn tests fix up checksums of damaged model files with zlib themselves.
if(TARGET nn_tests)
  target_link_libraries(nn_tests PRIVATE ZLIB::ZLIB)
endif()
# ...and read networks exported from PyTorch by train/export_nn.py (Debian's
# Python, which has torch): made once per build into
# <build>/tests/torch_fixtures, remade when the exporter or the network
# definitions change (tests/nn/torch_fixtures.h reads them). Without torch
# the fixtures are not made and the tests that need them fail, naming the
# missing file (reconfigure with -USPARSEFACE_HAVE_TORCH once torch is in).
if(TARGET nn_tests)
  set(SPARSEFACE_TORCH_PYTHON /usr/bin/python3)
  set(torch_fixture_dir ${CMAKE_CURRENT_BINARY_DIR}/torch_fixtures)
  if(NOT DEFINED SPARSEFACE_HAVE_TORCH)
    execute_process(COMMAND ${SPARSEFACE_TORCH_PYTHON} -c "import torch"
                    RESULT_VARIABLE torch_missing OUTPUT_QUIET ERROR_QUIET)
    if(torch_missing)
      set(SPARSEFACE_HAVE_TORCH OFF CACHE BOOL "Debian's /usr/bin/python3 has torch (the nn tests' fixtures)")
    else()
      set(SPARSEFACE_HAVE_TORCH ON CACHE BOOL "Debian's /usr/bin/python3 has torch (the nn tests' fixtures)")
    endif()
  endif()
  if(SPARSEFACE_HAVE_TORCH)
    set(torch_fixture_files)
    foreach(fixture drnet frnet)
      if(fixture STREQUAL "drnet")
        set(args --in-channels 6 --width 32 --size 64 --input-scale 0.01 --input-range 100 --seed 11)
      else()
        set(args --in-channels 1 --width 32 --size 64 --embedding --seed 12)
      endif()
      set(outputs ${torch_fixture_dir}/${fixture}.sfnn ${torch_fixture_dir}/${fixture}.in ${torch_fixture_dir}/${fixture}.out)
      add_custom_command(
        OUTPUT ${outputs}
        COMMAND ${CMAKE_COMMAND} -E make_directory ${torch_fixture_dir}
        COMMAND ${SPARSEFACE_TORCH_PYTHON} ${PROJECT_SOURCE_DIR}/train/export_nn.py ${args}
                -o ${torch_fixture_dir}/${fixture}.sfnn --write-input ${torch_fixture_dir}/${fixture}.in
                --write-output ${torch_fixture_dir}/${fixture}.out
        DEPENDS ${PROJECT_SOURCE_DIR}/train/export_nn.py ${PROJECT_SOURCE_DIR}/train/nets.py
        COMMENT "PyTorch fixture for the nn tests: ${fixture}"
        VERBATIM)
      list(APPEND torch_fixture_files ${outputs})
    endforeach()
    add_custom_target(torch_fixtures DEPENDS ${torch_fixture_files})
    add_dependencies(nn_tests torch_fixtures)
  else()
    message(WARNING "/usr/bin/python3 has no torch: the nn tests' PyTorch fixtures are not made and those tests fail")
  endif()
  target_compile_definitions(nn_tests PRIVATE
    SPARSEFACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SPARSEFACE_TORCH_FIXTURES="${torch_fixture_dir}")
endif()
# The exporter's refusals, in Python (train/export_nn.py needs Debian's torch).
if(TARGET nn_tests)
  add_test(NAME nn_export_refusals COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/nn/export_nn_refusals.py)
endif()
# FRNet's training script: AM-Softmax, augmentation, resume, and two ranks
# under torch.distributed.run (gloo) ending with identical parameters.
if(TARGET nn_tests)
  add_test(NAME train_frnet
    COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/train/tests -t ${PROJECT_SOURCE_DIR}/train/tests)
  set_tests_properties(train_frnet PROPERTIES TIMEOUT 300)
endif()
