# Outside implementations the evaluations compare against. Each is optional:
# the project builds and passes its tests without them, and the evaluation
# lists only the methods that were built.
option(SPARSEFACE_OPEN3D "Build Open3D's ICP as the registration reference (Debian's libopen3d-dev)" ON)
if(SPARSEFACE_OPEN3D)
  find_package(Open3D QUIET GLOBAL)
  if(Open3D_FOUND)
    add_subdirectory(open3d)
  else()
    message(STATUS "Open3D not found: the registration evaluation runs without its reference (scripts/bootstrap.sh installs libopen3d-dev)")
  endif()
endif()
