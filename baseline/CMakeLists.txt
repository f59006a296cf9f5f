# terrain_baseline: the paper's baselines behind terrain::Locator (QOTA's quadtree, with and
# without the last-triangle check), a ray caster (Embree 3), a physics engine's terrain (Bullet 3)
# and a geometry library's hinted locate (CGAL), kept out of the core so that the core stays
# standard-library only.
find_package(embree 3 CONFIG REQUIRED)
# Bullet 3 (single precision, as engines ship it): CMake's FindBullet module.
find_package(Bullet REQUIRED)
find_package(CGAL CONFIG REQUIRED)

add_library(terrain_baseline
  src/bullet_locators.cpp
  src/cgal_locator.cpp
  src/embree_locator.cpp
  src/grid_cell_locator.cpp
  src/locators.cpp
  src/qota_locators.cpp
  src/quadtree.cpp
)
add_library(terrain::baseline ALIAS terrain_baseline)
target_include_directories(terrain_baseline PUBLIC include)
# PUBLIC: embree_locator.h includes <embree3/rtcore.h>. An imported target's include directories
# are SYSTEM already, so Embree's headers stay out of our warnings wherever they are installed.
target_link_libraries(terrain_baseline PUBLIC terrain::core embree PRIVATE terrain::warnings)
# PRIVATE: bullet_locators.h forward-declares Bullet's classes. SYSTEM: Bullet's headers are not
# ours to warn about.
target_include_directories(terrain_baseline SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
target_link_libraries(terrain_baseline PRIVATE ${BULLET_LIBRARIES} CGAL::CGAL)
