# The kernels' stores against the bounds of their arrays (test_batch_bounds.cpp): the kernels
# built a second time, with guard values after each array of a batch (TRIAX_BATCH_GUARD_SLOTS),
# and beside them only what the test needs, so that nothing in the binary has the engine's layout.
# The including project gives TRIAX_CATCH_MAIN, the library that holds Catch2's main().
set(triax_granular_dir ${CMAKE_CURRENT_LIST_DIR}/../../granular)
add_library(triax_kernels_guarded STATIC
  ${triax_granular_dir}/src/kernels/Kernels.cpp
  ${triax_granular_dir}/src/ReferenceContacts.cpp
  ${triax_granular_dir}/src/BodyStore.cpp
)
target_include_directories(triax_kernels_guarded PUBLIC ${triax_granular_dir}/include PRIVATE ${triax_granular_dir}/src)
target_compile_definitions(triax_kernels_guarded PUBLIC TRIAX_BATCH_GUARD_SLOTS=8)
target_link_libraries(triax_kernels_guarded PRIVATE triax_warnings hwy::hwy)

add_executable(triax_tests_bounds ${CMAKE_CURRENT_LIST_DIR}/test_batch_bounds.cpp)
target_link_libraries(triax_tests_bounds PRIVATE triax_kernels_guarded ${TRIAX_CATCH_MAIN} triax_warnings)
