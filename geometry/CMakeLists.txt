add_library(sparseface_geometry
  quaternion.cpp
  rigid_transform.cpp
  point_cloud.cpp
  kdtree.cpp
  cell_grid.cpp
  normals.cpp
  icp_target.cpp
  icp_estimators.cpp
  icp.cpp
  map_geometry.cpp
  map_fill.cpp
  coordinate_map.cpp
)
target_include_directories(sparseface_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(sparseface_geometry SYSTEM PUBLIC ${NANOFLANN_INCLUDE_DIR})
target_link_libraries(sparseface_geometry
  PUBLIC sparseface_frames sparseface_common Eigen3::Eigen
  PRIVATE sparseface_warnings)
