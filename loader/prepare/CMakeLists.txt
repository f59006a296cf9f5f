# terrain_prepare: input file to sharded, indexed terrain (tf-pack and the server's --terrain).
find_package(GDAL CONFIG REQUIRED)  # the mosaic's VRT
add_library(terrain_prepare src/mosaic.cpp src/prepare.cpp)
add_library(terrain::prepare ALIAS terrain_prepare)
target_include_directories(terrain_prepare PUBLIC include)
target_link_libraries(terrain_prepare PUBLIC terrain::pack PRIVATE terrain::loader terrain::simplify
                      GDAL::GDAL terrain::warnings)
