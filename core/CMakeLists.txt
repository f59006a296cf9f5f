# terrain_core: the mesh, its tables and the locators. Standard library only: no gRPC, GDAL or
# logging, so every other module can link it and it builds and tests fast.
add_library(terrain_core
  src/body.cpp
  src/core_locators.cpp
  src/edit.cpp
  src/grid_index.cpp
  src/grid_locator.cpp
  src/grid_surface.cpp
  src/height_grid.cpp
  src/locator.cpp
  src/mesh_builder.cpp
  src/mesh_checks.cpp
  src/stride.cpp
  src/surface.cpp
  src/text_safety.cpp
  src/walk.cpp
)
add_library(terrain::core ALIAS terrain_core)
target_include_directories(terrain_core PUBLIC include PRIVATE src)
target_link_libraries(terrain_core PRIVATE terrain::warnings)
