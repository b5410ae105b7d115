find_package(Catch2 2 REQUIRED)
include(Catch)

# ctest runs tests side by side, each with as many OpenMP threads as cores: threads that spin
# while they wait then starve the other tests' threads (a 2 s test took 2 min). They sleep instead.
set(TRIAX_TEST_ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

# Tests of the granular core, one file per subject: the physics against analytic and
# independent results (the fixtures read packing files, so formats/ comes along), and the file formats.
function(triax_test_executable name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE triax_granular triax_formats Catch2::Catch2WithMain triax_warnings)
  target_compile_definitions(${name} PRIVATE TRIAX_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  # --warn NoTests: a name ctest cannot pass whole (a semicolon splits it) matches no test and fails.
  catch_discover_tests(${name} EXTRA_ARGS --warn NoTests PROPERTIES ENVIRONMENT "${TRIAX_TEST_ENVIRONMENT}")
endfunction()

triax_test_executable(triax_tests_physics
  granular/test_contact_law.cpp
  granular/test_wall_collect.cpp
  granular/test_collision.cpp
  granular/test_oblique_impact.cpp
  granular/test_drag.cpp
  granular/test_momentum.cpp
  granular/test_neighbor_list.cpp
  granular/test_threads.cpp
  granular/test_dashpot.cpp
  granular/test_rolling.cpp
  granular/test_integration.cpp
  granular/test_membrane.cpp
  granular/test_restart.cpp
  granular/test_body_rows.cpp
  granular/test_decomposition.cpp
  granular/test_rank_domain.cpp
)
# The kernels' stores inside their arrays, on a guarded build of the kernels.
set(TRIAX_CATCH_MAIN Catch2::Catch2WithMain)
include(kernels/bounds.cmake)
catch_discover_tests(triax_tests_bounds EXTRA_ARGS --warn NoTests PROPERTIES ENVIRONMENT "${TRIAX_TEST_ENVIRONMENT}")

triax_test_executable(triax_tests_io
  formats/test_config.cpp
  formats/test_particle_csv.cpp
)

# The command line, end to end.
add_test(NAME cli_sim COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_sim.sh $<TARGET_FILE:triax>
         ${CMAKE_CURRENT_SOURCE_DIR}/data)

# The scenarios' building blocks: preparation, sample files.
triax_test_executable(triax_tests_scenarios
  scenarios/test_placement.cpp
  scenarios/test_triaxial_config.cpp
  scenarios/test_preparation.cpp
  scenarios/test_triaxial_run.cpp
  scenarios/test_stress_servo.cpp
  scenarios/test_run_summary.cpp
  scenarios/test_sample_tiling.cpp
  scenarios/test_band_report.cpp
  scenarios/test_study_plan.cpp
)
target_link_libraries(triax_tests_scenarios PRIVATE triax_scenarios)
add_test(NAME cli_prepare COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_prepare.sh $<TARGET_FILE:triax>
         ${PROJECT_SOURCE_DIR}/scenarios/configs)

# The Simbody platen against its analytic dynamics, and the coupler with grains.
triax_test_executable(triax_tests_platen
  rigid/test_platen.cpp
  coupling/test_coupler.cpp
  coupling/test_carried_ring.cpp
)
target_link_libraries(triax_tests_platen PRIVATE triax_coupling)
add_test(NAME cli_run COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_run.sh $<TARGET_FILE:triax>
         ${CMAKE_CURRENT_SOURCE_DIR}/data)
add_test(NAME cli_analysis COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_analysis.sh $<TARGET_FILE:triax>
         ${CMAKE_CURRENT_SOURCE_DIR}/data)
add_test(NAME cli_study COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_study.sh $<TARGET_FILE:triax>
         ${CMAKE_CURRENT_SOURCE_DIR}/data ${PROJECT_SOURCE_DIR}/scripts)
# One rank on its own and under mpiexec; more ranks refused.
add_test(NAME cli_ranks COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_ranks.sh $<TARGET_FILE:triax>
         ${CMAKE_CURRENT_SOURCE_DIR}/data)
# The servos' tracking goals on the small preset.
add_test(NAME cli_servos COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_servos.sh $<TARGET_FILE:triax>
         ${CMAKE_CURRENT_SOURCE_DIR}/data)
set_tests_properties(cli_sim cli_prepare cli_run cli_analysis cli_study cli_ranks cli_servos PROPERTIES ENVIRONMENT "${TRIAX_TEST_ENVIRONMENT}")
# The result writers' arithmetic (the critical state line, the kept section).
add_test(NAME result_writers COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_result_writers.py
         ${PROJECT_SOURCE_DIR}/scripts)

# The shear-band analysis against exact answers.
triax_test_executable(triax_tests_analysis
  analysis/test_local_measures.cpp
  analysis/test_correlation.cpp
  analysis/test_band_geometry.cpp
)
target_link_libraries(triax_tests_analysis PRIVATE triax_analysis)
