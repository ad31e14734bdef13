# Python bindings for training (train/): Debian's interpreter, where
# python3-numpy and python3-torch live, not whatever python3 is first on PATH.
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Interpreter the bindings are built for")
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(_sparseface MODULE sparseface_module.cpp)
target_link_libraries(_sparseface PRIVATE sparseface_eval sparseface_synth sparseface_io sparseface_warnings)
# The package folder (python/sparseface) gets the extension next to its
# __init__.py in the build tree, so PYTHONPATH=<build>/python works.
set_target_properties(_sparseface PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/sparseface)
configure_file(sparseface/__init__.py ${CMAKE_CURRENT_BINARY_DIR}/sparseface/__init__.py COPYONLY)

add_test(NAME python_bindings
  COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
set_tests_properties(python_bindings PROPERTIES
  ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};SPARSEFACE_FACEMODEL=${SPARSEFACE_DEFAULT_FACEMODEL}"
  TIMEOUT 600)
