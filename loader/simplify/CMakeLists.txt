# terrain_simplify: greedy-insertion TIN simplification of a DEM (Garland and Heckbert 1995) on
# CGAL's Delaunay triangulation. CGAL is header-only and slow to compile: it stays PRIVATE and
# in one source file, so nothing that includes tin_simplifier.h pays for it.
find_package(CGAL CONFIG REQUIRED)

add_library(terrain_simplify src/tin_simplifier.cpp)
add_library(terrain::simplify ALIAS terrain_simplify)
target_include_directories(terrain_simplify PUBLIC include)
target_link_libraries(terrain_simplify PUBLIC terrain::core PRIVATE CGAL::CGAL terrain::warnings)
