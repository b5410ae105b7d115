# The upper platen as a Simbody multibody system. Simbody stays inside this library: its
# headers reach only src/, the public header speaks Eigen.
find_package(Simbody REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(triax_rigid src/PlatenSystem.cpp)
target_include_directories(triax_rigid PUBLIC include)
# Simbody 3.7's headers predate C++20 (its index types' operator== turn ambiguous there).
set_target_properties(triax_rigid PROPERTIES CXX_STANDARD 17)
# Debian's Simbody is built without NDEBUG, and some of its inline classes change layout with it
# (StateImpl): with Release's -DNDEBUG, realizeTopology() crashes. Undefine it for this target.
target_compile_options(triax_rigid PRIVATE -UNDEBUG)
target_link_libraries(triax_rigid PUBLIC Eigen3::Eigen PRIVATE SimTKsimbody SimTKmath SimTKcommon triax_warnings)
