# io: files in and out. PLY point clouds and PNG images for looking at data,
# and the project's own checksummed dataset format (FORMAT.md) for records
# (records.h) and IR recordings.
add_library(sparseface_io
  ply.cpp
  png.cpp
  colormap.cpp
  colorize.cpp
  record_codec.cpp
  dataset_writer.cpp
  dataset_reader.cpp
  dataset_file.cpp
)
target_include_directories(sparseface_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_io
  PUBLIC sparseface_geometry sparseface_frames
  PRIVATE sparseface_warnings PNG::PNG ZLIB::ZLIB)
