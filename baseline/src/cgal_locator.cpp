#include "terrain/cgal_locator.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Constrained_triangulation_face_base_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_data_structure_2.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <stdexcept>
#include <utility>
#include <vector>

namespace terrain {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<uint32_t, Kernel>;
using FaceBase = CGAL::Constrained_triangulation_face_base_2<
    Kernel, CGAL::Triangulation_face_base_with_info_2<TriangleId, Kernel>>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
// The constraints are the mesh's own edges, which never cross.
using Cdt =
    CGAL::Constrained_Delaunay_triangulation_2<Kernel, Tds, CGAL::No_constraint_intersection_tag>;

double Area2(const TriangleMesh& mesh, TriangleId t) {
    const LatticePoint a = mesh.corner(t, 0), b = mesh.corner(t, 1), c = mesh.corner(t, 2);
    return (double(b.x) - a.x) * (double(c.y) - a.y) - (double(b.y) - a.y) * (double(c.x) - a.x);
}

}  // namespace

struct CgalLocator::Triangulation {
    Cdt cdt;
    std::vector<Cdt::Face_handle> faces;  // our triangle's face (none for shard padding)
};

CgalLocator::CgalLocator(const Terrain& terrain)
    : Locator(terrain), t_(std::make_unique<Triangulation>()) {
    const TriangleMesh& mesh = terrain.mesh;
    if (mesh.surface_triangle_count() == 0)
        throw std::runtime_error("cgal locator: the mesh has no triangles");
    // The corners of real triangles (padding vertices repeat real positions), in lattice units.
    std::vector<bool> used(mesh.vertex_count(), false);
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
        if (Area2(mesh, t) == 0) continue;
        for (uint32_t v : mesh.triangle(t)) used[v] = true;
    }
    std::vector<std::pair<Cdt::Point, uint32_t>> points;
    for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
        if (used[v]) points.emplace_back(Cdt::Point(mesh.vertex(v).xy.x, mesh.vertex(v).xy.y), v);
    }
    Cdt& cdt = t_->cdt;
    cdt.insert(points.begin(), points.end());  // spatially sorted by CGAL
    points = {};
    std::vector<Cdt::Vertex_handle> handles(mesh.vertex_count());
    for (const Cdt::Vertex_handle v : cdt.finite_vertex_handles()) handles[v->info()] = v;
    try {
        // Every edge once: from the triangle of the lower id, or the border's only one.
        for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
            if (Area2(mesh, t) == 0) continue;
            const auto& corners = mesh.triangle(t);
            for (size_t k = 0; k < 3; ++k) {
                const TriangleId across = mesh.neighbors(t)[k];
                if (across != kNoTriangle && across < t) continue;
                cdt.insert_constraint(handles[corners[k]], handles[corners[(k + 1) % 3]]);
            }
        }
    } catch (const std::exception& e) {
        throw std::runtime_error(std::string("cgal locator: the mesh's edges cross (") + e.what() +
                                 ")");
    }
    for (const Cdt::Face_handle f : cdt.all_face_handles()) f->info() = kNoTriangle;
    t_->faces.resize(mesh.triangle_count());
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t) {
        if (Area2(mesh, t) == 0) continue;
        const auto& corners = mesh.triangle(t);
        Cdt::Face_handle face;
        if (!cdt.is_face(handles[corners[0]], handles[corners[1]], handles[corners[2]], face))
            throw std::runtime_error("cgal locator: triangle " + std::to_string(t) +
                                     " is not a face of the constrained triangulation");
        face->info() = t;
        t_->faces[t] = face;
    }
}

CgalLocator::~CgalLocator() = default;

size_t CgalLocator::MemoryBytes() const {
    const Cdt& cdt = t_->cdt;
    return cdt.number_of_vertices() * sizeof(Cdt::Vertex) +
           cdt.number_of_faces() * sizeof(Cdt::Face) +
           t_->faces.capacity() * sizeof(Cdt::Face_handle);
}

Locator::Found CgalLocator::Find(const Session& session, LatticePoint q, LocateCost& cost) const {
    cost.zone = Zone::kIndex;  // CGAL's orientation tests are not exposed: left 0
    const Cdt& cdt = t_->cdt;
    const Cdt::Face_handle hint =
        session.triangle < t_->faces.size() ? t_->faces[session.triangle] : Cdt::Face_handle();
    Cdt::Locate_type type;
    int index = 0;
    const Cdt::Face_handle face = cdt.locate(Cdt::Point(q.x, q.y), type, index, hint);
    const TriangleMesh& mesh = terrain_.mesh;
    auto admits = [&](Cdt::Face_handle f) {
        return f->info() != kNoTriangle && mesh.Contains(f->info(), q);
    };
    switch (type) {
        case Cdt::FACE:
            return {face->info()};
        case Cdt::EDGE:
            // On an edge: of its two faces, the one our tie-break gives it to.
            if (admits(face)) return {face->info()};
            if (admits(face->neighbor(index))) return {face->neighbor(index)->info()};
            return {};
        case Cdt::VERTEX: {
            auto around = cdt.incident_faces(face->vertex(index));
            const auto first = around;
            do {
                if (!cdt.is_infinite(around) && admits(around)) return {around->info()};
            } while (++around != first);
            return {};
        }
        case Cdt::OUTSIDE_CONVEX_HULL:
        case Cdt::OUTSIDE_AFFINE_HULL:
            break;
    }
    return {};
}

}  // namespace terrain
