// Every locator by name: the core's and the baselines', for command lines and benchmarks.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "terrain/locator.h"

namespace terrain {

// "qota", "qota-local", "embree", "bullet-mesh", "bullet-heightfield", "cgal" from the baselines,
// the rest from MakeCoreLocator. Returns null for an unknown name. Throws std::runtime_error if
// Embree cannot build its scene, or for bullet-heightfield on a terrain that is not a complete
// grid; std::invalid_argument for nas-grid on a terrain without a grid layout.
[[nodiscard]] std::unique_ptr<Locator> MakeLocator(std::string_view name, const Terrain& terrain);

// Every name MakeLocator knows, ours first: nas, nas-grid, nas-zones, qota, qota-local, embree,
// bullet-mesh, bullet-heightfield, cgal, grid-index, brute.
[[nodiscard]] std::vector<std::string> AllLocatorNames();

}  // namespace terrain
