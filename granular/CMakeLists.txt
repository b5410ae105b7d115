# The DEM core: bodies, the contact law, walls, neighbour search, stepping. Physics alone: the
# files it is read from and written to are formats/.
add_library(triax_granular
  src/BodyStore.cpp
  src/Model.cpp
  src/Membrane.cpp
  src/NeighborList.cpp
  src/Simulation.cpp
  src/BodyContactPass.cpp
  src/SimulationRanks.cpp
  src/SimulationRankState.cpp
  src/Decomposition.cpp
  src/ReferenceSimulation.cpp
  src/PairKernelPortable.cpp
  src/PairKernelAvx512.cpp
  src/IntegrationPortable.cpp
  src/IntegrationAvx512.cpp
  src/WallLawPortable.cpp
  src/WallLawAvx512.cpp
  src/WallCollectPortable.cpp
  src/WallCollectAvx512.cpp
  src/WallContactList.cpp
)
target_include_directories(triax_granular PUBLIC include)
target_link_libraries(triax_granular
  PUBLIC OpenMP::OpenMP_CXX
  PRIVATE triax_warnings)

# Only the *Avx512 files are built for AVX-512; they run only where the CPU reports it (runtime
# check). The two integration sweeps, and the two wall collections, must do identical arithmetic:
# no contraction into FMAs.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag("-mavx512f -mavx512dq -mavx512vl -mfma" TRIAX_COMPILER_HAS_AVX512)
if(TRIAX_COMPILER_HAS_AVX512)
  set_source_files_properties(src/PairKernelAvx512.cpp src/WallLawAvx512.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mavx512vl;-mfma")
  set_source_files_properties(src/IntegrationAvx512.cpp src/WallCollectAvx512.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mavx512vl;-ffp-contract=off")
endif()
set_source_files_properties(src/IntegrationPortable.cpp src/WallCollectPortable.cpp PROPERTIES
                            COMPILE_OPTIONS "-ffp-contract=off")
