// Basic value types of the terrain core: positions, lattice points, triangle ids, attributes.
#pragma once

#include <cstdint>
#include <limits>

namespace terrain {

// A position in the terrain's source CRS (for example UTM metres), as the caller gives it.
struct Vec2 {
    double x = 0;
    double y = 0;
};

struct Vec3 {
    double x = 0;
    double y = 0;
    double z = 0;
};

// A plan position on the mesh's integer lattice (see TriangleMesh: the lattice makes the
// orientation predicate exact). Coordinates lie in [-2^29, 2^29].
struct LatticePoint {
    int32_t x = 0;
    int32_t y = 0;
    friend bool operator==(LatticePoint, LatticePoint) = default;
};

// Index of a triangle in a TriangleMesh.
using TriangleId = uint32_t;
inline constexpr TriangleId kNoTriangle = std::numeric_limits<uint32_t>::max();

// Per-triangle attributes in one byte: the paper's "no entry" mark and a class/material id.
struct TriangleAttributes {
    static constexpr uint8_t kBlockedBit = 0x80;
    static constexpr uint8_t kMaxClass = 0x7f;
    uint8_t bits = 0;

    [[nodiscard]] constexpr bool blocked() const { return (bits & kBlockedBit) != 0; }
    [[nodiscard]] constexpr uint8_t material() const { return bits & kMaxClass; }
    static constexpr TriangleAttributes Make(bool blocked, uint8_t material) {
        return {static_cast<uint8_t>((blocked ? kBlockedBit : 0) | (material & kMaxClass))};
    }
};

// Axis-aligned bounds in the source CRS.
struct Bounds {
    double min_x = 0, min_y = 0, max_x = 0, max_y = 0;
    [[nodiscard]] double width() const { return max_x - min_x; }
    [[nodiscard]] double height() const { return max_y - min_y; }
};

}  // namespace terrain
