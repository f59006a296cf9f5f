#include "terrain/bullet_locators.h"

#include <BulletCollision/CollisionShapes/btHeightfieldTerrainShape.h>
#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace terrain {
namespace {

// btCollisionWorld::ClosestRayResultCallback, keeping which triangle of the shape was hit (its
// part and index, which the closest-hit callback drops).
struct ClosestTriangleHit final : btCollisionWorld::RayResultCallback {
    int part = -1, index = -1;
    btScalar addSingleResult(btCollisionWorld::LocalRayResult& hit, bool) override {
        m_closestHitFraction = hit.m_hitFraction;
        m_collisionObject = hit.m_collisionObject;
        if (hit.m_localShapeInfo != nullptr) {
            part = hit.m_localShapeInfo->m_shapePart;
            index = hit.m_localShapeInfo->m_triangleIndex;
        }
        return hit.m_hitFraction;
    }
};

[[noreturn]] void NotAGrid(const std::string& why) {
    throw std::runtime_error("bullet-heightfield: " + why +
                             ": Bullet's heightfield holds a complete regular grid only (use "
                             "bullet-mesh for TINs and rasters with voids)");
}

}  // namespace

BulletLocator::BulletLocator(const Terrain& terrain)
    : Locator(terrain), quantum_(terrain.mesh.frame().quantum) {
    const TriangleMesh& mesh = terrain.mesh;
    if (mesh.surface_triangle_count() == 0)
        throw std::runtime_error("bullet locator: the mesh has no triangles");
    double lowest = INFINITY, highest = -INFINITY;
    for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
        lowest = std::min(lowest, double(mesh.vertex(v).z));
        highest = std::max(highest, double(mesh.vertex(v).z));
    }
    z_origin_ = (lowest + highest) / 2;
    low_ = static_cast<float>(lowest - z_origin_);
    high_ = static_cast<float>(highest - z_origin_);
    ray_top_ = high_ + 1;
    ray_bottom_ = low_ - 1;
}

BulletLocator::~BulletLocator() = default;

void BulletLocator::Place(std::unique_ptr<btCollisionShape> shape, double origin_x, double origin_y,
                          double origin_z) {
    shape_ = std::move(shape);
    object_ = std::make_unique<btCollisionObject>();
    object_->setCollisionShape(shape_.get());
    btTransform placed;
    placed.setIdentity();
    placed.setOrigin(btVector3(btScalar(origin_x), btScalar(origin_y), btScalar(origin_z)));
    object_->setWorldTransform(placed);
}

bool BulletLocator::Cast(LatticePoint q, int& part, int& triangle_index) const {
    const auto x = static_cast<btScalar>(q.x * quantum_);
    const auto y = static_cast<btScalar>(q.y * quantum_);
    btTransform from, to;
    from.setIdentity();
    to.setIdentity();
    from.setOrigin(btVector3(x, y, ray_top_));
    to.setOrigin(btVector3(x, y, ray_bottom_));
    ClosestTriangleHit hit;
    // rayTestSingle reads the object and its shape only; it takes them non-const.
    btCollisionWorld::rayTestSingle(from, to, object_.get(), shape_.get(),
                                    object_->getWorldTransform(), hit);
    if (!hit.hasHit()) return false;
    part = hit.part;
    triangle_index = hit.index;
    return true;
}

BulletHeightfieldLocator::BulletHeightfieldLocator(const Terrain& terrain)
    : BulletLocator(terrain) {
    const TriangleMesh& mesh = terrain.mesh;
    // The grid's spacing in lattice units from the first real triangle (a half cell), its
    // extent from the bounds; every corner must then sit on a grid node.
    double min_x = std::numeric_limits<double>::infinity(), min_y = min_x;
    double max_x = -min_x, max_y = -min_x;
    for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
        const MeshVertex& mv = mesh.vertex(v);
        min_x = std::min(min_x, double(mv.xy.x));
        max_x = std::max(max_x, double(mv.xy.x));
        min_y = std::min(min_y, double(mv.xy.y));
        max_y = std::max(max_y, double(mv.xy.y));
    }
    auto area2 = [&](TriangleId t) {
        const LatticePoint a = mesh.corner(t, 0), b = mesh.corner(t, 1), c = mesh.corner(t, 2);
        return (double(b.x) - a.x) * (double(c.y) - a.y) -
               (double(b.y) - a.y) * (double(c.x) - a.x);
    };
    TriangleId first = 0;
    while (first < mesh.triangle_count() && area2(first) == 0) ++first;
    double step_x = 0, step_y = 0;
    for (int i = 0; i < 3; ++i) {
        for (int k = 0; k < 3; ++k) {
            step_x = std::max(step_x,
                              std::fabs(double(mesh.corner(first, i).x) - mesh.corner(first, k).x));
            step_y = std::max(step_y,
                              std::fabs(double(mesh.corner(first, i).y) - mesh.corner(first, k).y));
        }
    }
    const double columns = std::round((max_x - min_x) / step_x) + 1;
    const double rows = std::round((max_y - min_y) / step_y) + 1;
    if (!(columns >= 2 && rows >= 2 && columns * rows < 2e9)) NotAGrid("no grid cell found");
    const double dx = (max_x - min_x) / (columns - 1), dy = (max_y - min_y) / (rows - 1);
    const auto width = static_cast<uint32_t>(columns), length = static_cast<uint32_t>(rows);
    cells_x_ = width - 1;
    const size_t cells = size_t{cells_x_} * (length - 1);
    if (mesh.surface_triangle_count() != 2 * cells) {
        NotAGrid(std::to_string(mesh.surface_triangle_count()) + " triangles where a " +
                 std::to_string(width) + " x " + std::to_string(length) + " grid has " +
                 std::to_string(2 * cells));
    }

    heights_.assign(size_t{width} * length, std::numeric_limits<float>::quiet_NaN());
    triangles_.assign(2 * cells, kNoTriangle);
    int flipped = -1;  // Bullet's split: 0 the (i+1, j)-(i, j+1) diagonal, 1 the other
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
        if (area2(t) == 0) continue;  // shard padding
        uint32_t ci[3], cj[3];
        for (int k = 0; k < 3; ++k) {
            const LatticePoint p = mesh.corner(t, k);
            const double fi = (p.x - min_x) / dx, fj = (p.y - min_y) / dy;
            const double i = std::round(fi), j = std::round(fj);
            if (std::fabs(fi - i) > 0.01 || std::fabs(fj - j) > 0.01)
                NotAGrid("a vertex lies off the grid");
            ci[k] = static_cast<uint32_t>(i);
            cj[k] = static_cast<uint32_t>(j);
            heights_[size_t{cj[k]} * width + ci[k]] =
                static_cast<float>(mesh.vertex(mesh.triangle(t)[size_t(k)]).z - z_origin_);
        }
        const uint32_t i0 = std::min({ci[0], ci[1], ci[2]}), j0 = std::min({cj[0], cj[1], cj[2]});
        if (std::max({ci[0], ci[1], ci[2]}) != i0 + 1 || std::max({cj[0], cj[1], cj[2]}) != j0 + 1)
            NotAGrid("a triangle is not half of a cell");
        // The cell corner it lacks: (0, 0), (1, 0), (0, 1) or (1, 1) from (i0, j0).
        bool has[2][2] = {};
        for (int k = 0; k < 3; ++k) has[ci[k] - i0][cj[k] - j0] = true;
        // Bullet's split (processAllTriangles): unflipped, its first triangle lacks (i+1, j+1)
        // and its second (i, j); flipped, the first lacks (i+1, j) and the second (i, j+1).
        const int split = !has[1][1] || !has[0][0] ? 0 : 1;
        const int half = split == 0 ? (has[1][1] ? 1 : 0) : (has[1][0] ? 1 : 0);
        if (flipped == -1) flipped = split;
        if (split != flipped) NotAGrid("cells are split on both diagonals (a raster with voids?)");
        TriangleId& slot = triangles_[(size_t{j0} * cells_x_ + i0) * 2 + size_t(half)];
        if (slot != kNoTriangle) NotAGrid("two triangles cover one half cell");
        slot = t;
    }

    min_x_ = min_x;
    min_y_ = min_y;
    dx_ = dx;
    dy_ = dy;
    flipped_ = flipped == 1;
    // Bullet centres the shape on its bounding box: place it at the grid's centre.
    auto shape = std::make_unique<btHeightfieldTerrainShape>(
        int(width), int(length), heights_.data(), low_, high_, 2, flipped == 1);
    shape->setLocalScaling(
        btVector3(btScalar(dx * quantum_), btScalar(dy * quantum_), btScalar(1)));
    Place(std::move(shape), (min_x + max_x) / 2 * quantum_, (min_y + max_y) / 2 * quantum_,
          (double(low_) + high_) / 2);
}

BulletHeightfieldLocator::~BulletHeightfieldLocator() = default;

size_t BulletHeightfieldLocator::MemoryBytes() const {
    return heights_.capacity() * sizeof(float) + triangles_.capacity() * sizeof(TriangleId) +
           sizeof(btHeightfieldTerrainShape) + sizeof(btCollisionObject);
}

Locator::Found BulletHeightfieldLocator::Find(const Session&, LatticePoint q,
                                              LocateCost& cost) const {
    cost.zone = Zone::kIndex;  // Bullet's cell and triangle tests are not exposed: left 0
    int column = -1, row = -1;
    if (!Cast(q, column, row) || column < 0 || row < 0 || uint32_t(column) >= cells_x_) return {};
    // Bullet 3.24 names the cell it hit (its column as the shape part, its row as the triangle
    // index), not which of its two triangles: the point's side of the cell's diagonal says.
    const double u = (q.x - min_x_) / dx_ - column, v = (q.y - min_y_) / dy_ - row;
    const int half = flipped_ ? (v > u ? 0 : 1) : (u + v < 1 ? 0 : 1);
    const size_t slot = (size_t(row) * cells_x_ + size_t(column)) * 2 + size_t(half);
    if (slot >= triangles_.size()) return {};
    return {triangles_[slot]};
}

BulletMeshLocator::BulletMeshLocator(const Terrain& terrain, uint32_t part_triangles)
    : BulletLocator(terrain),
      part_triangles_(std::clamp<uint32_t>(part_triangles, 1, kPartTriangles)) {
    const TriangleMesh& mesh = terrain.mesh;
    vertices_.resize(size_t{mesh.vertex_count()} * 3);
    for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
        const MeshVertex& mv = mesh.vertex(v);
        vertices_[3 * size_t{v}] = static_cast<float>(mv.xy.x * quantum_);
        vertices_[3 * size_t{v} + 1] = static_cast<float>(mv.xy.y * quantum_);
        vertices_[3 * size_t{v} + 2] = static_cast<float>(mv.z - z_origin_);
    }
    // In the mesh's order (padding included: a padding triangle has no area, so no ray hits
    // it), in parts: Bullet's quantized BVH packs the triangle index into 21 bits (a mesh of
    // over 2M triangles in one part crashed it) and the part number beside it in 10.
    indices_.resize(size_t{mesh.triangle_count()} * 3);
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t)
        for (int k = 0; k < 3; ++k)
            indices_[3 * size_t{t} + size_t(k)] = static_cast<int>(mesh.triangle(t)[size_t(k)]);
    arrays_ = std::make_unique<btTriangleIndexVertexArray>();
    for (uint32_t first = 0; first < mesh.triangle_count(); first += part_triangles_) {
        btIndexedMesh part;
        part.m_numTriangles = int(std::min(part_triangles_, mesh.triangle_count() - first));
        part.m_triangleIndexBase =
            reinterpret_cast<const unsigned char*>(indices_.data() + 3 * size_t{first});
        part.m_triangleIndexStride = int(3 * sizeof(int));
        part.m_numVertices = int(mesh.vertex_count());
        part.m_vertexBase = reinterpret_cast<const unsigned char*>(vertices_.data());
        part.m_vertexStride = int(3 * sizeof(float));
        part.m_vertexType = PHY_FLOAT;
        arrays_->addIndexedMesh(part, PHY_INTEGER);
    }
    auto shape = std::make_unique<btBvhTriangleMeshShape>(arrays_.get(), true, true);
    btOptimizedBvh* bvh = shape->getOptimizedBvh();
    bvh_bytes_ = sizeof(btBvhTriangleMeshShape) + sizeof(btOptimizedBvh) +
                 size_t(bvh->getQuantizedNodeArray().capacity()) * sizeof(btQuantizedBvhNode) +
                 size_t(bvh->getSubtreeInfoArray().capacity()) * sizeof(btBvhSubtreeInfo) +
                 size_t(bvh->getLeafNodeArray().capacity()) * sizeof(btOptimizedBvhNode);
    Place(std::move(shape), 0, 0, 0);
}

BulletMeshLocator::~BulletMeshLocator() = default;

size_t BulletMeshLocator::MemoryBytes() const {
    return vertices_.capacity() * sizeof(float) + indices_.capacity() * sizeof(int) + bvh_bytes_;
}

Locator::Found BulletMeshLocator::Find(const Session&, LatticePoint q, LocateCost& cost) const {
    cost.zone = Zone::kIndex;  // Bullet's node and triangle tests are not exposed: left 0
    int part = -1, index = -1;
    if (!Cast(q, part, index) || part < 0 || index < 0) return {};
    const uint64_t t = uint64_t(part) * part_triangles_ + uint64_t(index);
    if (t >= terrain_.mesh.triangle_count()) return {};
    return {static_cast<TriangleId>(t)};
}

}  // namespace terrain
