# The link lines tell the same story as the includes (scripts/check_layers.py
# checks those): the device libraries reach none of the lab's libraries or
# outside baselines, however indirectly. Called once every target exists; a
# violation stops the configure step with the chain that breaks the rule.
set(SPARSEFACE_DEVICE_LIBRARIES
  sparseface_common sparseface_frames sparseface_geometry sparseface_io sparseface_capture
  sparseface_nn_kernels sparseface_nn sparseface_pipeline)
set(SPARSEFACE_LAB_LIBRARIES
  sparseface_synth sparseface_capture_sim sparseface_eval sparseface_apps sparseface_open3d sparseface_onednn
  sparseface_opencv_stereo sparseface_opencv_imgproc sparseface_opencv_calib3d)

function(_sparseface_reaches target chain)
  if(NOT TARGET ${target})
    return()
  endif()
  get_target_property(aliased ${target} ALIASED_TARGET)
  if(aliased)
    set(target ${aliased})
  endif()
  get_target_property(links ${target} LINK_LIBRARIES)
  get_target_property(interface_links ${target} INTERFACE_LINK_LIBRARIES)
  foreach(dep IN LISTS links interface_links)
    if(dep MATCHES "^\\$<LINK_ONLY:(.*)>$")
      set(dep ${CMAKE_MATCH_1})
    endif()
    if(dep IN_LIST SPARSEFACE_LAB_LIBRARIES OR dep MATCHES "(^|/)(lib)?opencv|Open3D")
      message(FATAL_ERROR "layers: ${chain} -> ${dep}: device code may not link the lab or outside baselines "
                          "(docs/ARCHITECTURE.md)")
    endif()
    if(dep MATCHES "^sparseface_" AND NOT dep STREQUAL "sparseface_warnings")
      _sparseface_reaches(${dep} "${chain} -> ${dep}")
    endif()
  endforeach()
endfunction()

function(sparseface_check_layers)
  foreach(lib IN LISTS SPARSEFACE_DEVICE_LIBRARIES)
    _sparseface_reaches(${lib} ${lib})
  endforeach()
endfunction()
