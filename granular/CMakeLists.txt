# The DEM core: bodies, the contact law, walls, neighbour search, stepping, and its file formats.
add_library(triax_granular
  src/BodyStore.cpp
  src/Model.cpp
  src/NeighborList.cpp
  src/Simulation.cpp
  src/ReferenceSimulation.cpp
  src/Config.cpp
  src/ParticleCsv.cpp
  src/PackingFile.cpp
  src/AtomicFile.cpp
)
target_include_directories(triax_granular PUBLIC include)
target_link_libraries(triax_granular
  PUBLIC OpenMP::OpenMP_CXX
  PRIVATE tomlplusplus::tomlplusplus triax_warnings)
