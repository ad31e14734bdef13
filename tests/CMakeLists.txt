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

# One test binary per component: tests/<component>/*_test.cpp.
foreach(component geometry io synth capture baselines apps)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/*_test.cpp)
  if(sources AND TARGET sparseface_${component})
    sparseface_test(${component}_tests SOURCES ${sources} LIBS sparseface_${component})
  endif()
endforeach()
# The io tests read back PNG and damage files with libpng and zlib themselves.
if(TARGET io_tests)
  target_link_libraries(io_tests PRIVATE PNG::PNG ZLIB::ZLIB)
endif()
# The apps tests run the sparseface executable as a separate process.
if(TARGET apps_tests)
  add_dependencies(apps_tests sparseface)
  target_compile_definitions(apps_tests PRIVATE SPARSEFACE_EXE="$<TARGET_FILE:sparseface>")
endif()
# The ICP tests register the protocol's synthetic pairs against their truth.
if(TARGET geometry_tests)
  target_link_libraries(geometry_tests PRIVATE sparseface_synth)
endif()
# The Open3D comparison runs both ICPs on the protocol's synthetic pairs.
if(TARGET baselines_tests)
  target_link_libraries(baselines_tests PRIVATE sparseface_synth)
endif()
# The registration evaluation's tests parse its JSON.
if(TARGET apps_tests)
  target_link_libraries(apps_tests PRIVATE nlohmann_json::nlohmann_json)
endif()
