# Open3D's RegistrationICP with PROTOCOLS.md's baseline settings, behind a
# header that shows no Open3D type (so only this library compiles against it).
find_package(OpenMP REQUIRED GLOBAL)
add_library(sparseface_open3d open3d_icp.cpp)
target_include_directories(sparseface_open3d PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_open3d
  PUBLIC sparseface_geometry
  PRIVATE Open3D::Open3D OpenMP::OpenMP_CXX sparseface_warnings)
target_compile_definitions(sparseface_open3d PUBLIC SPARSEFACE_HAVE_OPEN3D=1)
