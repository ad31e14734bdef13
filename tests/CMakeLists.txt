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
foreach(component geometry io synth apps)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/*_test.cpp)
  if(sources AND TARGET sparseface_${component})
    sparseface_test(${component}_tests SOURCES ${sources} LIBS sparseface_${component})
  endif()
endforeach()
