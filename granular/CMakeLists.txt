# The DEM core: bodies, the contact law, walls, neighbour search, stepping. Physics alone: the
# files it is read from and written to are formats/.
add_library(triax_granular
  src/BodyStore.cpp
  src/Model.cpp
  src/Membrane.cpp
  src/NeighborList.cpp
  src/AttachedMembrane.cpp
  src/Simulation.cpp
  src/BodyContactPass.cpp
  src/SimulationRanks.cpp
  src/SimulationRebuild.cpp
  src/RankWindow.cpp
  src/RankDomain.cpp
  src/Decomposition.cpp
  src/ReferenceSimulation.cpp
  src/ReferenceContacts.cpp
  src/WallContactList.cpp
  src/kernels/Kernels.cpp
)
target_include_directories(triax_granular PUBLIC include PRIVATE src)
target_link_libraries(triax_granular
  PUBLIC OpenMP::OpenMP_CXX
  PRIVATE triax_warnings hwy::hwy)

# The loops (src/kernels) are compiled once per instruction set by Highway and chosen at run time.
