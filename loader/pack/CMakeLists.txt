# terrain_pack: writes and memory-maps terrain packs (docs/pack-format.md). xxHash checksums.
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)

add_library(terrain_pack src/pack_checks.cpp src/pack_format.cpp src/pack_reader.cpp
            src/pack_writer.cpp)
add_library(terrain::pack ALIAS terrain_pack)
target_include_directories(terrain_pack PUBLIC include PRIVATE src)
target_link_libraries(terrain_pack PUBLIC terrain::core PRIVATE PkgConfig::XXHASH terrain::warnings)
