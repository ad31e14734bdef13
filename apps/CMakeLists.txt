# The command-line tools: option parsing and printing over eval/ and the
# device libraries. One library of subcommands (so the CLI tests can run
# them) and the `sparseface` executable.
add_library(sparseface_apps
  options.cpp
  cmd_gen.cpp
  cmd_demo.cpp
  cmd_eval.cpp
  cmd_eval_recognition.cpp
  cmd_eval_unlock.cpp
  cmd_record.cpp
  cmd_nn.cpp
  cmd_nn_info.cpp
  cmd_bench.cpp
)
target_include_directories(sparseface_apps PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sparseface_apps
  PUBLIC sparseface_eval CLI11::CLI11
  PRIVATE sparseface_warnings nlohmann_json::nlohmann_json Threads::Threads)

add_executable(sparseface main.cpp)
target_compile_definitions(sparseface PRIVATE SPARSEFACE_VERSION="${PROJECT_VERSION}")
target_link_libraries(sparseface PRIVATE sparseface_apps sparseface_warnings)
