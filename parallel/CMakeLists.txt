# The processes of a job: a single one, or the ranks of an MPI job (Open MPI, its C API without
# the deprecated C++ bindings). The only code that includes MPI.
add_library(triax_parallel src/Ranks.cpp src/MpiRankLink.cpp)
target_include_directories(triax_parallel PUBLIC include)
target_compile_definitions(triax_parallel PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
target_link_libraries(triax_parallel PUBLIC triax_granular PRIVATE MPI::MPI_C triax_warnings)
