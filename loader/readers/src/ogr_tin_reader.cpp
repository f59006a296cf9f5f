#include "terrain/ogr_tin_reader.h"

#include <ogrsf_frmts.h>

#include <array>
#include <bit>
#include <string>
#include <unordered_map>

#include "gdal_support.h"
#include "terrain/load_error.h"

namespace terrain {
namespace {

// Exact coordinates as bits (with -0 folded into +0): corners written twice by two features
// are bit-identical, and anything else is a different point.
struct PointKey {
    uint64_t x, y, z;
    friend bool operator==(const PointKey&, const PointKey&) = default;
};

struct PointKeyHash {
    size_t operator()(const PointKey& k) const {
        // splitmix64-style mixing: lattice-like coordinates differ only in a few bits.
        auto mix = [](uint64_t v) {
            v ^= v >> 30;
            v *= 0xbf58476d1ce4e5b9ULL;
            v ^= v >> 27;
            v *= 0x94d049bb133111ebULL;
            return v ^ (v >> 31);
        };
        return static_cast<size_t>(mix(k.x) ^ mix(k.y + 0x9e3779b97f4a7c15ULL) ^
                                   mix(k.z + 0x6a09e667f3bcc909ULL));
    }
};

class TinCollector {
  public:
    TinCollector(MeshInput& mesh, std::string where) : mesh_(mesh), where_(std::move(where)) {}

    void Feature(const OGRFeature& feature) {
        fid_ = feature.GetFID();
        if (const OGRGeometry* g = feature.GetGeometryRef()) Geometry(*g);
    }

  private:
    [[noreturn]] void Fail(const std::string& fault) const {
        throw LoadError(where_ + ": feature " + std::to_string(fid_) + ": " + fault);
    }

    void Geometry(const OGRGeometry& g) {
        if (g.IsEmpty()) return;
        switch (wkbFlatten(g.getGeometryType())) {
            case wkbTriangle:
            case wkbPolygon:
                return Polygon(*g.toPolygon());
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
                Fail(std::string("a ") + g.getGeometryName() +
                     " is not a triangle (TIN, POLYHEDRALSURFACE, TRIANGLE or Polygon Z)");
        }
    }

    void Polygon(const OGRPolygon& polygon) {
        if (polygon.IsEmpty()) return;
        if (!polygon.Is3D()) Fail("the geometry has no Z (heights)");
        if (polygon.getNumInteriorRings() != 0) Fail("a polygon with holes is not a triangle");
        const OGRLinearRing& ring = *polygon.getExteriorRing();
        int n = ring.getNumPoints();
        if (n == 4 && ring.get_IsClosed()) n = 3;
        if (n != 3)
            Fail("a polygon with " + std::to_string(ring.get_IsClosed() ? n - 1 : n) +
                 " corners is not a triangle");
        std::array<uint32_t, 3> tri;
        for (int i = 0; i < 3; ++i)
            tri[static_cast<size_t>(i)] = PointIndex({ring.getX(i), ring.getY(i), ring.getZ(i)});
        mesh_.triangles.push_back(tri);
    }

    uint32_t PointIndex(const Vec3& p) {
        const PointKey key{std::bit_cast<uint64_t>(p.x + 0.0), std::bit_cast<uint64_t>(p.y + 0.0),
                           std::bit_cast<uint64_t>(p.z + 0.0)};
        const auto [it, added] =
            index_.try_emplace(key, static_cast<uint32_t>(mesh_.points.size()));
        if (added) {
            if (mesh_.points.size() >= UINT32_MAX) Fail("more than 2^32 - 1 distinct corners");
            mesh_.points.push_back(p);
        }
        return it->second;
    }

    MeshInput& mesh_;
    std::string where_;
    GIntBig fid_ = OGRNullFID;
    std::unordered_map<PointKey, uint32_t, PointKeyHash> index_;
};

}  // namespace

TinTerrain ReadOgrTin(const std::string& path, const std::string& layer_name) {
    detail::GdalErrorCapture errors;
    GDALDatasetUniquePtr ds = detail::OpenVectorDataset(path, errors);
    OGRLayer& layer = detail::FindLayer(*ds, path, layer_name);
    TinTerrain out;
    out.source = path;
    out.surface_name = layer.GetName();
    out.crs = detail::CrsFromSpatialRef(layer.GetSpatialRef());
    const std::string where = path + ": layer '" + out.surface_name + "'";
    TinCollector collector(out.mesh, where);
    layer.ResetReading();
    errors.Clear();
    for (OGRFeatureUniquePtr f(layer.GetNextFeature()); f; f.reset(layer.GetNextFeature()))
        collector.Feature(*f);
    // A corrupt dataset ends the feature loop early: GDAL's failure tells it from the end.
    if (errors.failed()) throw LoadError(where + ": cannot read the features" + errors.Suffix());
    if (out.mesh.triangles.empty()) throw LoadError(where + ": no triangles in the layer");
    return out;
}

}  // namespace terrain
