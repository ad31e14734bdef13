# Warnings for the project's own targets: sparseface_warnings is linked
# PRIVATE by every target, so third-party headers (included as SYSTEM) stay quiet.
add_library(sparseface_warnings INTERFACE)
target_compile_options(sparseface_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align
  -Woverloaded-virtual -Wdouble-promotion -Wformat=2
  -Wimplicit-fallthrough)
if(SPARSEFACE_WERROR)
  target_compile_options(sparseface_warnings INTERFACE -Werror)
endif()
