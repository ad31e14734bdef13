# OpenCV's StereoSGBM and StereoBM on the simulated IR frames, the speckle
# decoder's comparison in `sparseface eval sensor`, behind a header that
# shows no OpenCV type.
add_library(sparseface_opencv_stereo opencv_stereo.cpp)
target_include_directories(sparseface_opencv_stereo PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_opencv_stereo
  PUBLIC sparseface_capture
  PRIVATE sparseface_opencv_calib3d sparseface_warnings)
target_compile_definitions(sparseface_opencv_stereo PUBLIC SPARSEFACE_HAVE_OPENCV_STEREO=1)
