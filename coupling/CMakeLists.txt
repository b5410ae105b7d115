# The fixed-step coupler: the only library that links both the granular core and the platen.
add_library(triax_coupling src/PlatenCoupler.cpp)
target_include_directories(triax_coupling PUBLIC include)
target_link_libraries(triax_coupling PUBLIC triax_granular triax_rigid PRIVATE triax_warnings)
