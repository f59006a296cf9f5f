// Answers as columns (v1::GroundColumns): what FillGround writes into one result message,
// written into row `row` of pre-sized columns instead.
#pragma once

#include <cstddef>
#include <cstdint>

#include "served_terrain.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

// GroundColumns.triangle's value for a row without a triangle.
inline constexpr uint32_t kNoTriangleColumn = kNoTriangle;
static_assert(kNoTriangle == UINT32_MAX, "the proto documents 4294967295");

class GroundColumnsWriter {
  public:
    // Sizes `out`'s columns to `rows` (normals too when `normals`), every row answering nothing
    // yet (UNSPECIFIED, NaN, no triangle).
    GroundColumnsWriter(v1::GroundColumns& out, size_t rows, bool normals);

    // Row `row`'s answer, the same values FillGround gives a result message (no slope: it is
    // acos(normal_z)).
    void Set(size_t row, const ServedTerrain& served, const LocateResult& located,
             const Session* session, double height_offset);

  private:
    v1::GroundColumns& out_;
    const bool normals_;
};

}  // namespace terrain::server
