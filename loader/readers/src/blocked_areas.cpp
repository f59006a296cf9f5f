#include "terrain/blocked_areas.h"

#include <ogrsf_frmts.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "gdal_support.h"
#include "terrain/load_error.h"
#include "terrain/raster_reader.h"

namespace terrain {
namespace {

// Checks the mesh and returns each triangle's plan centroid. Changes nothing, so that a file
// that fails to read leaves the mesh as it was.
std::vector<Vec2> Centroids(const MeshInput& mesh, const std::string& source) {
    const size_t n = mesh.triangles.size();
    if (!mesh.attributes.empty() && mesh.attributes.size() != n)
        throw LoadError(source + ": the mesh has " + std::to_string(mesh.attributes.size()) +
                        " attributes for " + std::to_string(n) + " triangles");
    std::vector<Vec2> centroids(n);
    for (size_t t = 0; t < n; ++t) {
        Vec2 sum;
        for (uint32_t v : mesh.triangles[t]) {
            if (v >= mesh.points.size())
                throw LoadError(source + ": mesh triangle " + std::to_string(t) + " names point " +
                                std::to_string(v) + " of " + std::to_string(mesh.points.size()));
            sum.x += mesh.points[v].x;
            sum.y += mesh.points[v].y;
        }
        centroids[t] = {sum.x / 3, sum.y / 3};
    }
    return centroids;
}

// A polygon as its rings (exterior and holes alike: the even-odd rule tells inside from
// outside across all of them) and the bounds of its exterior.
struct Area {
    std::vector<std::vector<Vec2>> rings;
    Bounds box;
};

bool Inside(const Area& area, Vec2 p) {
    bool inside = false;
    for (const auto& ring : area.rings) {
        const size_t n = ring.size();
        for (size_t i = 0, j = n - 1; i < n; j = i++) {
            const Vec2 a = ring[i], b = ring[j];
            if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x)
                inside = !inside;
        }
    }
    return inside;
}

class AreaCollector {
  public:
    explicit AreaCollector(std::string where) : where_(std::move(where)) {}

    void Feature(const OGRFeature& feature) {
        fid_ = feature.GetFID();
        if (const OGRGeometry* g = feature.GetGeometryRef()) Geometry(*g);
    }
    [[nodiscard]] std::vector<Area>& areas() { return areas_; }

  private:
    void Geometry(const OGRGeometry& g) {
        if (g.IsEmpty()) return;
        switch (wkbFlatten(g.getGeometryType())) {
            case wkbPolygon:
            case wkbTriangle:
                return Polygon(*g.toPolygon());
            case wkbCurvePolygon: {
                const std::unique_ptr<OGRGeometry> linear(g.getLinearGeometry());
                if (linear) Geometry(*linear);
                return;
            }
            case wkbTIN:
            case wkbPolyhedralSurface:
                for (const OGRPolygon* patch : *g.toPolyhedralSurface()) Polygon(*patch);
                return;
            case wkbMultiPolygon:
            case wkbMultiSurface:
            case wkbGeometryCollection:
                for (const OGRGeometry* part : *g.toGeometryCollection()) Geometry(*part);
                return;
            default:
                throw LoadError(where_ + ": feature " + std::to_string(fid_) + ": a " +
                                g.getGeometryName() + " is not an area");
        }
    }

    void Polygon(const OGRPolygon& polygon) {
        Area area;
        for (const OGRLinearRing* ring : polygon) {
            std::vector<Vec2> points;
            const int n = ring->getNumPoints();
            points.reserve(static_cast<size_t>(n));
            for (int i = 0; i < n; ++i) points.push_back({ring->getX(i), ring->getY(i)});
            if (points.size() >= 3) area.rings.push_back(std::move(points));
        }
        if (area.rings.empty()) return;
        const auto& outer = area.rings.front();
        area.box = {outer[0].x, outer[0].y, outer[0].x, outer[0].y};
        for (const Vec2 p : outer) {
            area.box.min_x = std::min(area.box.min_x, p.x);
            area.box.min_y = std::min(area.box.min_y, p.y);
            area.box.max_x = std::max(area.box.max_x, p.x);
            area.box.max_y = std::max(area.box.max_y, p.y);
        }
        areas_.push_back(std::move(area));
    }

    std::string where_;
    GIntBig fid_ = OGRNullFID;
    std::vector<Area> areas_;
};

// Centroids bucketed on a uniform grid (about 4 per cell), so that each polygon tests only the
// centroids near its bounds rather than every triangle.
class CentroidGrid {
  public:
    explicit CentroidGrid(const std::vector<Vec2>& points) : points_(points) {
        bool any = false;
        for (const Vec2 p : points) {
            if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
            if (!any) box_ = {p.x, p.y, p.x, p.y};
            any = true;
            box_.min_x = std::min(box_.min_x, p.x);
            box_.min_y = std::min(box_.min_y, p.y);
            box_.max_x = std::max(box_.max_x, p.x);
            box_.max_y = std::max(box_.max_y, p.y);
        }
        if (!any) return;
        side_ = std::clamp<size_t>(
            static_cast<size_t>(std::sqrt(static_cast<double>(points.size()) / 4)), 1, 4096);
        start_.assign(side_ * side_ + 1, 0);
        std::vector<size_t> cell(points.size(), kNone);
        for (size_t i = 0; i < points.size(); ++i) {
            const Vec2 p = points[i];
            if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
            cell[i] = Column(p.x) + Row(p.y) * side_;
            ++start_[cell[i] + 1];
        }
        for (size_t c = 0; c < side_ * side_; ++c) start_[c + 1] += start_[c];
        items_.resize(start_.back());
        std::vector<size_t> fill(start_.begin(), start_.end() - 1);
        for (size_t i = 0; i < points.size(); ++i)
            if (cell[i] != kNone) items_[fill[cell[i]]++] = static_cast<uint32_t>(i);
    }

    template <typename Visit>
    void ForEachIn(const Bounds& b, Visit visit) const {
        if (side_ == 0 || b.max_x < box_.min_x || b.min_x > box_.max_x || b.max_y < box_.min_y ||
            b.min_y > box_.max_y)
            return;
        const size_t c0 = Column(b.min_x), c1 = Column(b.max_x);
        const size_t r0 = Row(b.min_y), r1 = Row(b.max_y);
        for (size_t r = r0; r <= r1; ++r)
            for (size_t c = c0; c <= c1; ++c)
                for (size_t k = start_[r * side_ + c]; k < start_[r * side_ + c + 1]; ++k)
                    visit(items_[k], points_[items_[k]]);
    }

  private:
    static constexpr size_t kNone = SIZE_MAX;
    [[nodiscard]] size_t Bucket(double v, double lo, double hi) const {
        if (!(hi > lo)) return 0;
        const double f = (v - lo) / (hi - lo) * static_cast<double>(side_);
        if (!(f > 0)) return 0;
        // Before the conversion, which is undefined for f beyond size_t (a polygon corner at
        // 1e300, or infinity).
        if (!(f < static_cast<double>(side_))) return side_ - 1;
        return static_cast<size_t>(f);
    }
    [[nodiscard]] size_t Column(double x) const { return Bucket(x, box_.min_x, box_.max_x); }
    [[nodiscard]] size_t Row(double y) const { return Bucket(y, box_.min_y, box_.max_y); }

    const std::vector<Vec2>& points_;
    Bounds box_;
    size_t side_ = 0;
    std::vector<size_t> start_;
    std::vector<uint32_t> items_;
};

std::string Num(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.10g", v);
    return text;
}

std::string Extent(const Bounds& b) {
    return "x " + Num(b.min_x) + " .. " + Num(b.max_x) + ", y " + Num(b.min_y) + " .. " +
           Num(b.max_y);
}

// The plan bounds of the points the triangles use.
Bounds TerrainBounds(const MeshInput& mesh) {
    Bounds b{INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (const auto& t : mesh.triangles)
        for (uint32_t v : t) {
            const Vec3& p = mesh.points[v];  // Centroids checked the ids
            b.min_x = std::min(b.min_x, p.x);
            b.min_y = std::min(b.min_y, p.y);
            b.max_x = std::max(b.max_x, p.x);
            b.max_y = std::max(b.max_y, p.y);
        }
    return b;
}

// Calls `use(t, value)` for each triangle whose centroid falls in a data cell of band 1.
// Returns how many centroids fall on the raster at all; throws LoadError, naming both extents,
// when none does: the raster is of another place (or another CRS), and would silently do nothing.
template <typename Use>
uint64_t ForEachCellUnderCentroid(MeshInput& mesh, const std::string& raster_path,
                                  uint64_t max_memory_bytes, const char* role, Use use) {
    const std::vector<Vec2> centroids = Centroids(mesh, raster_path);
    const RasterTerrain raster =
        ReadRaster(raster_path, {.band = 1, .max_memory_bytes = max_memory_bytes});
    mesh.attributes.resize(centroids.size());
    const HeightGrid& g = raster.grid;
    // The outer edges of pixel (0, 0): samples stand at pixel centres.
    const double left = g.x0 - 0.5 * g.dx, top = g.y0 - 0.5 * g.dy;
    uint64_t covered = 0;
    for (size_t t = 0; t < centroids.size(); ++t) {
        const double c = std::floor((centroids[t].x - left) / g.dx);
        const double r = std::floor((centroids[t].y - top) / g.dy);
        if (!(c >= 0 && c < g.columns && r >= 0 && r < g.rows)) continue;  // also NaN
        ++covered;
        const float v = g.at(static_cast<uint32_t>(c), static_cast<uint32_t>(r));
        if (!std::isnan(v)) use(t, v);
    }
    if (covered == 0 && !centroids.empty()) {
        const double right = left + g.dx * g.columns, bottom = top + g.dy * g.rows;
        const Bounds extent{std::min(left, right), std::min(top, bottom), std::max(left, right),
                            std::max(top, bottom)};
        throw LoadError(raster_path + ": the " + role + " covers " + Extent(extent) +
                        ", which does not overlap the terrain (" + Extent(TerrainBounds(mesh)) +
                        "): not one triangle lies on it (is it in the terrain's CRS?)");
    }
    return covered;
}

}  // namespace

uint64_t MarkBlockedByPolygons(MeshInput& mesh, const std::string& polygon_path,
                               const std::string& layer_name) {
    const std::vector<Vec2> centroids = Centroids(mesh, polygon_path);
    detail::GdalErrorCapture errors;
    GDALDatasetUniquePtr ds = detail::OpenVectorDataset(polygon_path, errors);
    OGRLayer& layer = detail::FindLayer(*ds, polygon_path, layer_name);
    const std::string where = polygon_path + ": layer '" + layer.GetName() + "'";
    AreaCollector collector(where);
    layer.ResetReading();
    errors.Clear();
    for (OGRFeatureUniquePtr f(layer.GetNextFeature()); f; f.reset(layer.GetNextFeature()))
        collector.Feature(*f);
    if (errors.failed()) throw LoadError(where + ": cannot read the features" + errors.Suffix());

    // Which triangles are inside, before anything is changed: a layer that holds none is an
    // error (another place, another CRS, or an empty layer) and leaves the mesh as it was.
    std::vector<uint8_t> inside(centroids.size(), 0);
    uint64_t count = 0;
    Bounds areas{INFINITY, INFINITY, -INFINITY, -INFINITY};
    const CentroidGrid grid(centroids);
    for (const Area& area : collector.areas()) {
        areas.min_x = std::min(areas.min_x, area.box.min_x);
        areas.min_y = std::min(areas.min_y, area.box.min_y);
        areas.max_x = std::max(areas.max_x, area.box.max_x);
        areas.max_y = std::max(areas.max_y, area.box.max_y);
        grid.ForEachIn(area.box, [&](uint32_t t, Vec2 p) {
            if (!inside[t] && Inside(area, p)) {
                inside[t] = 1;
                ++count;
            }
        });
    }
    if (count == 0 && !centroids.empty()) {
        if (collector.areas().empty())
            throw LoadError(where + ": no polygon in the layer: nothing to block");
        throw LoadError(
            where + ": its polygons (" + Extent(areas) +
            ") hold no triangle's centroid (the terrain: " + Extent(TerrainBounds(mesh)) +
            "): nothing would be blocked (is it in the terrain's CRS?)");
    }
    mesh.attributes.resize(centroids.size());
    for (size_t t = 0; t < inside.size(); ++t) {
        TriangleAttributes& a = mesh.attributes[t];
        if (inside[t]) a = TriangleAttributes::Make(true, a.material());
    }
    return count;
}

uint64_t MarkBlockedByMask(MeshInput& mesh, const std::string& mask_raster,
                           uint64_t max_memory_bytes) {
    return ForEachCellUnderCentroid(mesh, mask_raster, max_memory_bytes, "blocked-area mask",
                                    [&](size_t t, float v) {
                                        TriangleAttributes& a = mesh.attributes[t];
                                        if (v != 0)
                                            a = TriangleAttributes::Make(true, a.material());
                                    });
}

uint64_t SetMaterialsFromRaster(MeshInput& mesh, const std::string& class_raster,
                                uint64_t max_memory_bytes) {
    return ForEachCellUnderCentroid(
        mesh, class_raster, max_memory_bytes, "class raster", [&](size_t t, float v) {
            TriangleAttributes& a = mesh.attributes[t];
            const float clamped = std::clamp(v, 0.0f, float{TriangleAttributes::kMaxClass});
            a = TriangleAttributes::Make(a.blocked(), static_cast<uint8_t>(std::lround(clamped)));
        });
}

}  // namespace terrain
