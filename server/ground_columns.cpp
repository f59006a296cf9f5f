#include "ground_columns.h"

#include <cmath>
#include <limits>

namespace terrain::server {

GroundColumnsWriter::GroundColumnsWriter(v1::GroundColumns& out, size_t rows, bool normals)
    : out_(out), normals_(normals) {
    const auto n = static_cast<int>(rows);
    out_.mutable_status()->Resize(n, v1::LOCATE_STATUS_UNSPECIFIED);
    out_.mutable_height()->Resize(n, std::numeric_limits<double>::quiet_NaN());
    out_.mutable_triangle()->Resize(n, kNoTriangleColumn);
    out_.mutable_tests()->Resize(n, 0);
    if (normals_) {
        out_.mutable_normal_x()->Resize(n, 0.0);
        out_.mutable_normal_y()->Resize(n, 0.0);
        out_.mutable_normal_z()->Resize(n, 0.0);
    }
}

void GroundColumnsWriter::Set(size_t row, const ServedTerrain& served, const LocateResult& located,
                              const Session* session, double height_offset) {
    const auto i = static_cast<int>(row);
    out_.set_status(i, served.StatusOf(located));
    out_.set_tests(i, located.cost.triangle_tests);
    out_.set_height(i, HasGround(located) ? located.height - height_offset : std::nan(""));
    if (located.triangle == kNoTriangle) return;
    out_.set_triangle(i, located.triangle);
    if (!normals_) return;
    const Vec3 n = GroundNormal(served, located, session);
    out_.set_normal_x(i, n.x);
    out_.set_normal_y(i, n.y);
    out_.set_normal_z(i, n.z);
}

}  // namespace terrain::server
