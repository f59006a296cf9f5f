#include "terrain/locators.h"

#include "terrain/bullet_locators.h"
#include "terrain/cgal_locator.h"
#include "terrain/embree_locator.h"
#include "terrain/grid_cell_locator.h"
#include "terrain/qota_locators.h"

namespace terrain {

std::unique_ptr<Locator> MakeLocator(std::string_view name, const Terrain& terrain) {
    if (name == "qota") return std::make_unique<QotaLocator>(terrain);
    if (name == "qota-local") {
        return std::make_unique<QotaLocator>(terrain, QotaOptions{.locality = true});
    }
    if (name == "embree") return std::make_unique<EmbreeLocator>(terrain);
    if (name == "bullet-heightfield") return std::make_unique<BulletHeightfieldLocator>(terrain);
    if (name == "bullet-mesh") return std::make_unique<BulletMeshLocator>(terrain);
    if (name == "cgal") return std::make_unique<CgalLocator>(terrain);
    if (name == "grid-cell") return std::make_unique<GridCellLocator>(terrain);
    return MakeCoreLocator(name, terrain);
}

std::vector<std::string> AllLocatorNames() {
    return {"nas",         "nas-grid",           "nas-zones", "qota",       "qota-local", "embree",
            "bullet-mesh", "bullet-heightfield", "cgal",      "grid-index", "grid-cell",  "brute"};
}

}  // namespace terrain
