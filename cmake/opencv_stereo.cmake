# OpenCV's stereo matchers (StereoSGBM, StereoBM) as the comparison for the
# speckle decoder. Debian's libopencv-calib3d-dev ships the libraries and
# headers without the CMake package (that comes with the much larger
# libopencv-dev), so they are found directly.
find_path(SPARSEFACE_OPENCV_INCLUDE opencv2/calib3d.hpp PATH_SUFFIXES opencv4)
find_library(SPARSEFACE_OPENCV_CORE opencv_core)
find_library(SPARSEFACE_OPENCV_IMGPROC opencv_imgproc)
find_library(SPARSEFACE_OPENCV_CALIB3D opencv_calib3d)
if(SPARSEFACE_OPENCV_INCLUDE AND SPARSEFACE_OPENCV_CORE AND SPARSEFACE_OPENCV_IMGPROC AND SPARSEFACE_OPENCV_CALIB3D)
  add_library(sparseface_opencv_stereo INTERFACE)
  target_include_directories(sparseface_opencv_stereo SYSTEM INTERFACE ${SPARSEFACE_OPENCV_INCLUDE})
  target_link_libraries(sparseface_opencv_stereo INTERFACE
    ${SPARSEFACE_OPENCV_CALIB3D} ${SPARSEFACE_OPENCV_IMGPROC} ${SPARSEFACE_OPENCV_CORE})
  set(SPARSEFACE_HAVE_OPENCV ON)
else()
  message(FATAL_ERROR "OpenCV calib3d not found: run scripts/bootstrap.sh (libopencv-calib3d-dev)")
endif()
