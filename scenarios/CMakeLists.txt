# The scenarios: a library of what the paper's tests are made of (sample preparation, the
# membrane system, their files), and the triax command, one subcommand per scenario.
add_library(triax_scenarios
  src/PrepareConfig.cpp
  src/RandomPlacement.cpp
  src/Preparation.cpp
  src/SampleFiles.cpp
)
target_include_directories(triax_scenarios PUBLIC include)
target_link_libraries(triax_scenarios PUBLIC triax_granular PRIVATE triax_warnings)

add_executable(triax
  main.cpp
  SimCommand.cpp
  BenchCommand.cpp
  PrepareCommand.cpp
  Progress.cpp
)
target_compile_definitions(triax PRIVATE TRIAX_VERSION="${PROJECT_VERSION}")
target_link_libraries(triax PRIVATE triax_scenarios triax_coupling CLI11::CLI11 triax_warnings)
