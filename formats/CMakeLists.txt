# The files of the DEM core: the run configuration (TOML), particle CSV, packing files, and the
# write-then-rename every file of triax goes through.
add_library(triax_formats
  src/Config.cpp
  src/ConfigTable.cpp
  src/ParticleCsv.cpp
  src/PackingFile.cpp
  src/AtomicFile.cpp
)
target_include_directories(triax_formats PUBLIC include)
target_link_libraries(triax_formats
  PUBLIC triax_granular tomlplusplus::tomlplusplus  # ConfigTable.hpp reads toml++ tables
  PRIVATE triax_warnings)
