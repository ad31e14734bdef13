# Outside implementations the evaluations compare against. Each is optional:
# the project builds and passes its tests without them, and the evaluation
# lists only the methods that were built. CI sets SPARSEFACE_REQUIRE_BASELINES
# so that a baseline it is meant to run cannot go missing silently.
option(SPARSEFACE_REQUIRE_BASELINES "Fail the configure step when a baseline (Open3D, oneDNN, OpenCV stereo) is missing" OFF)
function(sparseface_missing_baseline)
  string(JOIN "" what ${ARGV})
  if(SPARSEFACE_REQUIRE_BASELINES)
    message(FATAL_ERROR "${what} (SPARSEFACE_REQUIRE_BASELINES is on)")
  else()
    message(STATUS "${what}")
  endif()
endfunction()
option(SPARSEFACE_OPEN3D "Build Open3D's ICP as the registration reference (Debian's libopen3d-dev)" ON)
if(SPARSEFACE_OPEN3D)
  find_package(Open3D QUIET GLOBAL)
  if(Open3D_FOUND)
    add_subdirectory(open3d)
  else()
    sparseface_missing_baseline("Open3D not found: the registration evaluation runs without its reference (scripts/bootstrap.sh installs libopen3d-dev)")
  endif()
endif()

# OpenCV's stereo matchers (baselines/opencv), the speckle decoder's
# comparison.
if(TARGET sparseface_opencv_calib3d AND TARGET sparseface_capture)
  add_subdirectory(opencv)
else()
  sparseface_missing_baseline("OpenCV calib3d not found: sparseface eval sensor runs without StereoSGBM/StereoBM "
                              "(scripts/bootstrap.sh installs libopencv-calib3d-dev)")
endif()

# oneDNN's int8 executor (baselines/onednn), the whole-network reference for
# the int8 runtime. Found by hand: Debian's dnnl-config.cmake insists on
# OpenCL (its GPU runtime), which the CPU path never uses.
option(SPARSEFACE_ONEDNN "Build oneDNN's int8 executor as the int8 runtime's reference (Debian's libdnnl-dev)" ON)
if(SPARSEFACE_ONEDNN AND TARGET sparseface_nn)
  find_library(SPARSEFACE_DNNL_LIBRARY dnnl)
  find_path(SPARSEFACE_DNNL_INCLUDE_DIR oneapi/dnnl/dnnl.hpp)
  find_package(OpenMP QUIET)
  if(SPARSEFACE_DNNL_LIBRARY AND SPARSEFACE_DNNL_INCLUDE_DIR AND OpenMP_CXX_FOUND)
    add_subdirectory(onednn)
  else()
    sparseface_missing_baseline("oneDNN not found: sparseface bench nn runs without its oneDNN rows "
                                "(scripts/bootstrap.sh installs libdnnl-dev)")
  endif()
endif()
