# terrain_baseline: the paper's baselines behind terrain::Locator (QOTA's quadtree, with and
# without the last-triangle check) and a ray caster (Embree 3), kept out of the core so that the
# core stays standard-library only.
find_package(embree 3 CONFIG REQUIRED)

add_library(terrain_baseline
  src/embree_locator.cpp
  src/locators.cpp
  src/qota_locators.cpp
  src/quadtree.cpp
)
add_library(terrain::baseline ALIAS terrain_baseline)
target_include_directories(terrain_baseline PUBLIC include)
# PUBLIC: embree_locator.h includes <embree3/rtcore.h>. An imported target's include directories
# are SYSTEM already, so Embree's headers stay out of our warnings wherever they are installed.
target_link_libraries(terrain_baseline PUBLIC terrain::core embree PRIVATE terrain::warnings)
