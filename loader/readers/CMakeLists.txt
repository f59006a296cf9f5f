# terrain_loader: the file readers. Rasters through GDAL, LandXML TINs through expat, Wavefront
# OBJ and Stanford PLY by hand, OGR vector TINs, blocked areas and classes from polygons and
# rasters. Everything comes out as the core's HeightGrid / MeshInput; errors are
# terrain::LoadError.
find_package(GDAL CONFIG REQUIRED)
find_package(EXPAT REQUIRED)

add_library(terrain_loader
  src/blocked_areas.cpp
  src/gdal_support.cpp
  src/input_file.cpp
  src/landxml_reader.cpp
  src/obj_reader.cpp
  src/ogr_tin_reader.cpp
  src/ply_reader.cpp
  src/raster_reader.cpp
  src/terrain_reader.cpp
  src/text_numbers.cpp
)
add_library(terrain::loader ALIAS terrain_loader)
target_include_directories(terrain_loader PUBLIC include PRIVATE src)
target_link_libraries(terrain_loader
  PUBLIC terrain::core
  PRIVATE GDAL::GDAL EXPAT::EXPAT terrain::warnings)
