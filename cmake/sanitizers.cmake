# ASan + UBSan for the debug configuration (CMakePresets.json: debug-asan).
# UBSan aborts on the first report so that a test cannot pass over it.
if(SPARSEFACE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
