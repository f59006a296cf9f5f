# The loader: the only module that knows file formats (GDAL rasters, LandXML, OGR, OBJ), the TIN
# simplifier (CGAL) and the terrain pack. Each part is its own target.
add_subdirectory(readers)   # terrain_loader: rasters and TINs in, MeshInput / HeightGrid out
add_subdirectory(simplify)  # terrain_simplify: greedy-insertion TIN from a DEM (CGAL)
add_subdirectory(pack)      # terrain_pack: the sharded, checksummed, memory-mapped pack
add_subdirectory(prepare)   # terrain_prepare: any input to an indexed, sharded terrain
add_subdirectory(tf_pack)   # tf-pack: the command
