# OpenCV, for the lab side only: eval/ draws its plots with imgproc, and
# baselines/opencv runs StereoSGBM and StereoBM against the speckle decoder.
# Debian's libopencv-calib3d-dev ships the libraries and headers without the
# CMake package (that comes with the much larger libopencv-dev), so they are
# found directly. The device libraries never link OpenCV: without it they
# still build, and eval/ and the tools are left out with a message.
find_path(SPARSEFACE_OPENCV_INCLUDE opencv2/imgproc.hpp PATH_SUFFIXES opencv4)
find_library(SPARSEFACE_OPENCV_CORE opencv_core)
find_library(SPARSEFACE_OPENCV_IMGPROC opencv_imgproc)
find_library(SPARSEFACE_OPENCV_CALIB3D opencv_calib3d)
if(SPARSEFACE_OPENCV_INCLUDE AND SPARSEFACE_OPENCV_CORE AND SPARSEFACE_OPENCV_IMGPROC)
  add_library(sparseface_opencv_imgproc INTERFACE)
  target_include_directories(sparseface_opencv_imgproc SYSTEM INTERFACE ${SPARSEFACE_OPENCV_INCLUDE})
  target_link_libraries(sparseface_opencv_imgproc INTERFACE ${SPARSEFACE_OPENCV_IMGPROC} ${SPARSEFACE_OPENCV_CORE})
  if(SPARSEFACE_OPENCV_CALIB3D AND EXISTS "${SPARSEFACE_OPENCV_INCLUDE}/opencv2/calib3d.hpp")
    add_library(sparseface_opencv_calib3d INTERFACE)
    target_link_libraries(sparseface_opencv_calib3d INTERFACE ${SPARSEFACE_OPENCV_CALIB3D} sparseface_opencv_imgproc)
  endif()
else()
  message(STATUS "OpenCV imgproc not found: eval/, the tools and their tests are left out "
                 "(scripts/bootstrap.sh installs libopencv-calib3d-dev)")
endif()
