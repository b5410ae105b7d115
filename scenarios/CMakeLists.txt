# The scenarios: a library of what the paper's tests are made of (sample preparation, the
# membrane system, their files), and the triax command, one subcommand per scenario.
add_library(triax_scenarios
  src/TriaxialConfig.cpp
  src/RandomPlacement.cpp
  src/Preparation.cpp
  src/SampleFiles.cpp
  src/SampleTiling.cpp
  src/Hdf5File.cpp
  src/TriaxialTest.cpp
  src/StressServo.cpp
  src/VoigtModulus.cpp
  src/VolumeServo.cpp
  src/RunFiles.cpp
  src/TestRun.cpp
  src/GrainStates.cpp
  src/GrainAnalysis.cpp
  src/BandReport.cpp
  src/RunSummary.cpp
  src/StudyPlan.cpp
  src/StudyResults.cpp
  src/Study.cpp
)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
target_include_directories(triax_scenarios PUBLIC include)
target_compile_definitions(triax_scenarios PRIVATE TRIAX_STUDY_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot/triax_study_plot.py")
target_link_libraries(triax_scenarios PUBLIC triax_granular triax_formats triax_coupling triax_analysis PRIVATE hdf5::hdf5 nlohmann_json::nlohmann_json Threads::Threads triax_warnings)

# The presets of triax run, compiled in from scenarios/configs.
file(READ configs/small.toml TRIAX_SMALL_PRESET)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS configs/small.toml)
configure_file(Presets.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/Presets.hpp @ONLY)

add_executable(triax
  main.cpp
  RunCommand.cpp
  AnalyzeCommand.cpp
  PlotCommand.cpp
  SimCommand.cpp
  BenchCommand.cpp
  ContactLoopBench.cpp
  PrepareCommand.cpp
  TileCommand.cpp
  StudyCommand.cpp
  Progress.cpp
)
add_custom_target(triax_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/generated/TriaxVersion.hpp -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/generated/TriaxVersion.hpp
  COMMENT "triax version")
add_dependencies(triax triax_version)
target_include_directories(triax PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(triax PRIVATE TRIAX_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot/triax_plot.py")
target_link_libraries(triax PRIVATE triax_scenarios triax_coupling triax_analysis triax_parallel CLI11::CLI11 triax_warnings)
