// The physics-engine baselines: what a VR or game engine built on Bullet 3 does for terrain, one
// vertical ray test per query. "bullet-heightfield" is btHeightfieldTerrainShape (Bullet's
// terrain, for rasters); "bullet-mesh" is btBvhTriangleMeshShape (its BVH over an arbitrary
// triangle mesh, for TINs and rasters alike).
#pragma once

#include <cstddef>
#include <memory>
#include <string_view>
#include <vector>

#include "terrain/locator.h"

class btCollisionObject;
class btCollisionShape;
class btTriangleIndexVertexArray;

namespace terrain {

// Shared by both: a btCollisionObject over one shape, and btCollisionWorld::rayTestSingle from
// above the terrain's highest point to below its lowest, as btCollisionWorld::rayTest does for
// each object the broadphase passes (one object here, so no broadphase). Coordinates are
// Bullet's default single precision (what engines ship) in local metres from the lattice's
// origin, as the Embree baseline's: so float precision follows the terrain's extent, and answers
// on shared edges may be the neighbouring triangle (the tests' float tolerance). Queries are
// thread-safe (the shapes are read only). The blocked rule is Locator::Follow's walk, as for
// every locator that jumps.
class BulletLocator : public Locator {
  public:
    ~BulletLocator() override;

  protected:
    explicit BulletLocator(const Terrain& terrain);
    // Takes the shape, placed at `origin` (local metres).
    void Place(std::unique_ptr<btCollisionShape> shape, double origin_x, double origin_y,
               double origin_z);
    // The hit of the vertical ray at q: Bullet's shape part and triangle index, false if none.
    [[nodiscard]] bool Cast(LatticePoint q, int& part, int& triangle_index) const;

    double quantum_ = 1;
    // Heights are local too: less the middle of the terrain's range (float precision again).
    double z_origin_ = 0;
    float low_ = 0, high_ = 0;  // the terrain's lowest and highest local heights

  private:
    std::unique_ptr<btCollisionShape> shape_;
    std::unique_ptr<btCollisionObject> object_;
    float ray_top_ = 0, ray_bottom_ = 0;
};

// btHeightfieldTerrainShape over the raster the mesh was made from. Only a complete regular grid
// fits it (every cell split into its two triangles on one diagonal, no voids): the constructor
// throws std::runtime_error naming the reason otherwise (a TIN, or a raster with voids). Bullet
// reports the cell it hit; the point's side of the cell's diagonal gives the half, and a table of
// 4 bytes per triangle maps the half cell to our id.
class BulletHeightfieldLocator final : public BulletLocator {
  public:
    explicit BulletHeightfieldLocator(const Terrain& terrain);
    ~BulletHeightfieldLocator() override;
    [[nodiscard]] std::string_view name() const override { return "bullet-heightfield"; }
    // The heights Bullet reads (float per sample) and the cell-to-triangle table.
    [[nodiscard]] size_t MemoryBytes() const override;

  protected:
    [[nodiscard]] Found Find(const Session& session, LatticePoint q,
                             LocateCost& cost) const override;

  private:
    uint32_t cells_x_ = 0;                            // cells along x (samples - 1)
    double min_x_ = 0, min_y_ = 0, dx_ = 1, dy_ = 1;  // the grid, in lattice units
    bool flipped_ = false;                            // split on the (i, j)-(i+1, j+1) diagonal
    std::vector<float> heights_;         // Bullet's layout: row j (along +y) after row j - 1
    std::vector<TriangleId> triangles_;  // our id for (cell j * cells_x + i) * 2 + half
};

// btBvhTriangleMeshShape over the mesh (quantized AABB compression on, as Bullet recommends for
// large static meshes), in parts of up to kPartTriangles (its 21-bit triangle index): our
// TriangleId is part * part size + Bullet's triangle index.
class BulletMeshLocator final : public BulletLocator {
  public:
    // `part_triangles`: fewer than kPartTriangles (tests) gives more parts.
    explicit BulletMeshLocator(const Terrain& terrain, uint32_t part_triangles = kPartTriangles);
    ~BulletMeshLocator() override;
    [[nodiscard]] std::string_view name() const override { return "bullet-mesh"; }
    // The vertex and index arrays Bullet reads and its BVH's nodes.
    [[nodiscard]] size_t MemoryBytes() const override;

    static constexpr uint32_t kPartTriangles = 1u << 20;

  protected:
    [[nodiscard]] Found Find(const Session& session, LatticePoint q,
                             LocateCost& cost) const override;

  private:
    uint32_t part_triangles_;
    std::vector<float> vertices_;
    std::vector<int> indices_;
    std::unique_ptr<btTriangleIndexVertexArray> arrays_;
    size_t bvh_bytes_ = 0;
};

}  // namespace terrain
