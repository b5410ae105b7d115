# The triax command: one executable, one subcommand per scenario.
add_executable(triax
  main.cpp
  SimCommand.cpp
  BenchCommand.cpp
  Progress.cpp
)
target_compile_definitions(triax PRIVATE TRIAX_VERSION="${PROJECT_VERSION}")
target_link_libraries(triax PRIVATE triax_granular CLI11::CLI11 triax_warnings)
