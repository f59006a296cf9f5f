# terrain_geo: coordinate frames (PROJ) and the ellipsoid's metric, so that requests may give
# positions in longitude/latitude, any CRS or a local east-north-up frame, and answers on
# geographic terrain are metric.
find_package(PROJ CONFIG REQUIRED)

add_library(terrain_geo
  src/crs_identity.cpp
  src/ellipsoid.cpp
  src/frame_spec.cpp
  src/frame_transform.cpp
  src/geodesic_path.cpp
)
add_library(terrain::geo ALIAS terrain_geo)
target_include_directories(terrain_geo PUBLIC include)
target_link_libraries(terrain_geo PUBLIC terrain::core PRIVATE PROJ::proj terrain::warnings)
