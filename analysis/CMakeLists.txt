# The paper's analysis: per-grain measures from a regular triangulation and its power cells.
# CGAL (and its -frounding-math) stays private to this library.
find_package(CGAL REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(triax_analysis src/LocalMeasures.cpp src/ContactCount.cpp src/Correlation.cpp src/BandGeometry.cpp)
target_include_directories(triax_analysis PUBLIC include)
target_link_libraries(triax_analysis PUBLIC triax_granular PRIVATE CGAL::CGAL Eigen3::Eigen triax_warnings)
