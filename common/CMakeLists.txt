# common/: errors as values, byte codecs, the CRC, the protocol's random
# generator. Every layer may use it; it uses nothing of the project.
add_library(sparseface_common result.cpp)
target_include_directories(sparseface_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_common PUBLIC ZLIB::ZLIB PRIVATE sparseface_warnings)
