# terrain_prepare: input file to sharded, indexed terrain (tf-pack and the server's --terrain).
add_library(terrain_prepare src/prepare.cpp)
add_library(terrain::prepare ALIAS terrain_prepare)
target_include_directories(terrain_prepare PUBLIC include)
target_link_libraries(terrain_prepare PUBLIC terrain::pack PRIVATE terrain::loader terrain::simplify
                      terrain::warnings)
