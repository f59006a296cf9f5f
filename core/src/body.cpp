#include "terrain/body.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace terrain {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Cross(Vec2 a, Vec2 b, Vec2 c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// A plane z = a x + b y + c, kept relative to a reference point so that large eastings do not
// cancel the slopes' digits.
struct Plane {
    Vec2 ref;
    double a = 0, b = 0, c = 0;  // z = a (x - ref.x) + b (y - ref.y) + c
    [[nodiscard]] double At(Vec2 p) const { return a * (p.x - ref.x) + b * (p.y - ref.y) + c; }
};

// The plane through three points; none when their plan positions are collinear.
std::optional<Plane> PlaneThrough(const Vec3& p, const Vec3& q, const Vec3& r, Vec2 ref) {
    const double x1 = q.x - p.x, y1 = q.y - p.y, z1 = q.z - p.z;
    const double x2 = r.x - p.x, y2 = r.y - p.y, z2 = r.z - p.z;
    const double area = x1 * y2 - x2 * y1;
    const double scale = std::max({std::abs(x1), std::abs(y1), std::abs(x2), std::abs(y2)});
    if (!(std::abs(area) > 1e-12 * scale * scale)) return std::nullopt;
    Plane plane;
    plane.ref = ref;
    plane.a = (z1 * y2 - z2 * y1) / area;
    plane.b = (x1 * z2 - x2 * z1) / area;
    plane.c = p.z + plane.a * (ref.x - p.x) + plane.b * (ref.y - p.y);
    return plane;
}

bool InTriangle(Vec2 a, Vec2 b, Vec2 c, Vec2 p) {
    const double d1 = Cross(a, b, p), d2 = Cross(b, c, p), d3 = Cross(c, a, p);
    const bool negative = d1 < 0 || d2 < 0 || d3<0, positive = d1> 0 || d2 > 0 || d3 > 0;
    return !(negative && positive);
}

double Squared(double x, double y) { return x * x + y * y; }

std::string Number(double x) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", x);
    return text;
}

// The squared distance from p to the segment ab (squares: no hypot on this path).
double SegmentDistance2(Vec2 a, Vec2 b, Vec2 p) {
    const double dx = b.x - a.x, dy = b.y - a.y, length2 = Squared(dx, dy);
    double t = length2 > 0 ? ((p.x - a.x) * dx + (p.y - a.y) * dy) / length2 : 0;
    t = std::clamp(t, 0.0, 1.0);
    return Squared(a.x + t * dx - p.x, a.y + t * dy - p.y);
}

// The highest point of one triangle's plane over its part of the disk, if they overlap.
struct Highest {
    double height = -std::numeric_limits<double>::infinity();
    Vec2 at;
};
std::optional<Highest> TriangleMaximum(const Vec2 corner[3], const float z[3], Vec2 centre,
                                       double radius) {
    const double radius2 = radius * radius;
    const bool centre_inside = InTriangle(corner[0], corner[1], corner[2], centre);
    bool overlaps = centre_inside;
    for (int i = 0; i < 3 && !overlaps; ++i) {
        overlaps = SegmentDistance2(corner[i], corner[(i + 1) % 3], centre) <= radius2;
    }
    if (!overlaps) return std::nullopt;
    const Vec3 p[3] = {{corner[0].x, corner[0].y, z[0]},
                       {corner[1].x, corner[1].y, z[1]},
                       {corner[2].x, corner[2].y, z[2]}};
    const std::optional<Plane> plane = PlaneThrough(p[0], p[1], p[2], centre);
    if (!plane) return std::nullopt;  // no area: no ground
    Highest best;
    auto consider = [&](Vec2 q, double h) {
        if (h > best.height) best = {h, q};
    };
    for (int i = 0; i < 3; ++i) {
        if (Squared(corner[i].x - centre.x, corner[i].y - centre.y) <= radius2) {
            consider(corner[i], z[i]);
        }
        // Where edge i crosses the circle: |a + t (b - a) - centre| = radius, t in [0, 1].
        const Vec2 a = corner[i], b = corner[(i + 1) % 3];
        const double dx = b.x - a.x, dy = b.y - a.y, fx = a.x - centre.x, fy = a.y - centre.y;
        const double qa = dx * dx + dy * dy, qb = 2 * (fx * dx + fy * dy);
        const double qc = Squared(fx, fy) - radius2;
        const double discriminant = qb * qb - 4 * qa * qc;
        if (qa > 0 && discriminant >= 0) {
            const double root = std::sqrt(discriminant);
            for (const double t : {(-qb - root) / (2 * qa), (-qb + root) / (2 * qa)}) {
                if (t < 0 || t > 1) continue;
                const Vec2 q{a.x + t * dx, a.y + t * dy};
                consider(q, plane->At(q));
            }
        }
    }
    // The circle's uphill point, or the centre on a level plane.
    const double slope = std::sqrt(Squared(plane->a, plane->b));
    const Vec2 uphill =
        slope > 0 ? Vec2{centre.x + radius * plane->a / slope, centre.y + radius * plane->b / slope}
                  : centre;
    if (InTriangle(corner[0], corner[1], corner[2], uphill)) consider(uphill, plane->At(uphill));
    if (centre_inside) consider(centre, plane->At(centre));
    return best;
}

}  // namespace

std::string Footprint::Problem(double max_extent) const {
    if (contacts.empty()) {
        if (!(radius > 0 && radius <= max_extent)) {
            return "a footprint needs contact points, or a disk's radius in (0, " +
                   Number(max_extent) + "] metres";
        }
        return "";
    }
    if (radius != 0) return "a footprint has contact points or a disk's radius, not both";
    if (contacts.size() > kMaxContacts) {
        return "a footprint has at most " + std::to_string(kMaxContacts) + " contact points";
    }
    for (size_t i = 0; i < contacts.size(); ++i) {
        const Vec2 c = contacts[i];
        if (!std::isfinite(c.x) || !std::isfinite(c.y) || std::hypot(c.x, c.y) > max_extent) {
            return "contact " + std::to_string(i) + " is not finite or farther than " +
                   Number(max_extent) + " metres from the body's origin";
        }
    }
    if (contacts.size() == 1) return "";
    if (contacts.size() == 2) {
        return "two contacts cannot hold a rigid body up; give one, or three or more around "
               "the origin";
    }
    // The origin strictly inside the contacts' convex hull (a car's centre lies on a diagonal
    // of its wheels: inside the hull, on the edge of two of their triangles), with a margin of
    // a millionth of the footprint's size. Then RestOn always finds a plane.
    double size = 0;
    for (const Vec2 c : contacts) size = std::max({size, std::abs(c.x), std::abs(c.y)});
    const double margin = 1e-6 * size * size;
    const Vec2 origin{0, 0};
    const size_t n = contacts.size();
    bool area = false;
    for (size_t i = 0; i < n && !area; ++i) {
        for (size_t j = i + 1; j < n && !area; ++j) {
            for (size_t k = j + 1; k < n && !area; ++k) {
                area = std::abs(Cross(contacts[i], contacts[j], contacts[k])) > margin;
            }
        }
    }
    if (!area) return "the contacts are on one line (the body would tip)";
    // Every edge of the hull (counter-clockwise: no contact to its right) has the origin
    // strictly to its left.
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) {
            const Vec2 a = contacts[i], b = contacts[j];
            if (i == j || Squared(b.x - a.x, b.y - a.y) <= margin * 1e-6) continue;
            bool hull_edge = true;
            for (size_t k = 0; k < n && hull_edge; ++k) {
                hull_edge = Cross(a, b, contacts[k]) >= -margin;
            }
            if (hull_edge && Cross(a, b, origin) <= margin) {
                return "the body's origin is not inside its contacts' convex hull (it would tip)";
            }
        }
    }
    return "";
}

void ContactPositions(const Footprint& footprint, Vec2 origin, double heading,
                      std::vector<Vec2>& out) {
    const double c = std::cos(heading), s = std::sin(heading);
    out.clear();
    for (const Vec2 p : footprint.contacts) {
        out.push_back({origin.x + p.x * c - p.y * s, origin.y + p.x * s + p.y * c});
    }
}

namespace {

// A resting plane z = a (x - origin.x) + b (y - origin.y) + c through contacts i, j and k.
struct RestPlane {
    double a = 0, b = 0, c = 0, clearance = 0;
    uint32_t i = 0, j = 0, k = 0;
};

// Whether `plane` beats `best`: lower at the origin; where two planes tie (the origin on the
// edge they share: a car's centre on its wheels' diagonal, the body balanced on it), the less
// tilted, so that the answer does not flip with rounding.
bool Beats(double a, double b, double c, const std::optional<RestPlane>& best) {
    if (!best) return true;
    const double tie = 1e-9 * (1 + std::abs(best->c));
    if (c > best->c + tie) return false;
    return c < best->c - tie || a * a + b * b < best->a * best->a + best->b * best->b;
}

// No contact's ground above the plane (a rounding's worth allowed); the largest gap under one.
bool Feasible(std::span<const Vec3> grounds, Vec2 origin, double a, double b, double c,
              double& clearance) {
    clearance = 0;
    for (const Vec3& g : grounds) {
        if (!std::isfinite(g.z)) continue;
        const double gap = a * (g.x - origin.x) + b * (g.y - origin.y) + c - g.z;
        if (gap < -1e-9 * (1 + std::abs(g.z))) return false;
        clearance = std::max(clearance, gap);
    }
    return true;
}

RestingPose PoseOf(const RestPlane& r, double heading) {
    RestingPose pose;
    pose.height = r.c;
    const double norm = std::sqrt(r.a * r.a + r.b * r.b + 1);
    pose.normal = {-r.a / norm, -r.b / norm, 1 / norm};
    const double cos_h = std::cos(heading), sin_h = std::sin(heading);
    pose.pitch = std::atan(r.a * cos_h + r.b * sin_h);
    pose.roll = std::atan(-r.a * sin_h + r.b * cos_h);
    pose.supports = {r.i, r.j, r.k};
    pose.clearance = r.clearance;
    return pose;
}

}  // namespace

std::optional<RestingPose> RestOn(std::span<const Vec3> grounds, Vec2 origin, double heading) {
    std::optional<RestPlane> best;
    const size_t n = grounds.size();
    auto on_ground = [&](size_t i) { return std::isfinite(grounds[i].z); };
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = i + 1; j < n; ++j) {
            for (size_t k = j + 1; k < n; ++k) {
                if (!on_ground(i) || !on_ground(j) || !on_ground(k)) continue;
                const Vec2 pi{grounds[i].x, grounds[i].y}, pj{grounds[j].x, grounds[j].y},
                    pk{grounds[k].x, grounds[k].y};
                if (!InTriangle(pi, pj, pk, origin)) continue;
                const std::optional<Plane> plane =
                    PlaneThrough(grounds[i], grounds[j], grounds[k], origin);
                double clearance = 0;
                if (!plane || !Beats(plane->a, plane->b, plane->c, best) ||
                    !Feasible(grounds, origin, plane->a, plane->b, plane->c, clearance)) {
                    continue;
                }
                best = RestPlane{plane->a,
                                 plane->b,
                                 plane->c,
                                 clearance,
                                 static_cast<uint32_t>(i),
                                 static_cast<uint32_t>(j),
                                 static_cast<uint32_t>(k)};
            }
        }
    }
    if (!best) return std::nullopt;
    return PoseOf(*best, heading);
}

DiskMaximum HighestUnderDisk(const Terrain& terrain, TriangleId start, Vec2 centre, double radius) {
    DiskMaximum out;
    out.height = kNaN;
    if (start == kNoTriangle || !terrain.IsTriangle(start)) return out;
    const LatticeFrame& frame = terrain.frame();
    // The triangles reached, in visiting order: a disk covers few, so a linear search of them
    // beats a hash set.
    std::vector<TriangleId> queue;
    queue.reserve(64);
    queue.push_back(start);
    double best = -std::numeric_limits<double>::infinity();
    for (size_t next = 0; next < queue.size(); ++next) {
        const TriangleId t = queue[next];
        const Terrain::Corners c = terrain.CornersOf(t);
        Vec2 corner[3];
        for (int i = 0; i < 3; ++i) corner[i] = frame.ToWorld(c.xy[i].x, c.xy[i].y);
        const std::optional<Highest> highest = TriangleMaximum(corner, c.z, centre, radius);
        if (!highest) continue;  // beyond the disk: its neighbours are reached otherwise
        ++out.triangles;
        if (highest->height > best) {
            best = highest->height;
            out.height = highest->height;
            out.at = highest->at;
            out.triangle = t;
        }
        for (const TriangleId n : terrain.NeighborsOf(t)) {
            if (n != kNoTriangle && std::find(queue.begin(), queue.end(), n) == queue.end() &&
                terrain.IsTriangle(n)) {
                queue.push_back(n);
            }
        }
    }
    return out;
}

Body::Body(Footprint footprint)
    : footprint_(std::move(footprint)), sessions_(std::max<size_t>(footprint_.contacts.size(), 1)) {
    footprint_.contacts.shrink_to_fit();
    at_.reserve(sessions_.size());
    grounds_.reserve(sessions_.size());
    // The triples the body can rest on are those whose plan triangle (in its own frame, where
    // the contacts never move) holds its origin: found once, each with the weights that turn
    // its three grounds into the plane (Cramer's rule, as PlaneThrough), so that an update only
    // weighs heights. Many contacts have many triples: then RestOn searches at each update.
    const std::vector<Vec2>& p = footprint_.contacts;
    const size_t n = p.size();
    for (size_t i = 0; i < n; ++i) {
        for (size_t j = i + 1; j < n; ++j) {
            for (size_t k = j + 1; k < n; ++k) {
                if (!InTriangle(p[i], p[j], p[k], {0, 0})) continue;
                const double x1 = p[j].x - p[i].x, y1 = p[j].y - p[i].y;
                const double x2 = p[k].x - p[i].x, y2 = p[k].y - p[i].y;
                const double area = x1 * y2 - x2 * y1;
                const double scale =
                    std::max({std::abs(x1), std::abs(y1), std::abs(x2), std::abs(y2)});
                if (!(std::abs(area) > 1e-12 * scale * scale)) continue;
                Support s;
                s.contact = {static_cast<uint8_t>(i), static_cast<uint8_t>(j),
                             static_cast<uint8_t>(k)};
                s.wa = {(y1 - y2) / area, y2 / area, -y1 / area};
                s.wb = {(x2 - x1) / area, -x2 / area, x1 / area};
                for (size_t m = 0; m < 3; ++m) {
                    s.wc[m] = (m == 0 ? 1.0 : 0.0) - p[i].x * s.wa[m] - p[i].y * s.wb[m];
                }
                supports_.push_back(s);
            }
        }
    }
    if (supports_.size() > kMaxSupports) supports_.clear();
    supports_.shrink_to_fit();
}

std::optional<RestingPose> Body::Rest(double heading) const {
    if (supports_.empty()) return RestOn(grounds_, {0, 0}, heading);
    std::optional<RestPlane> best;
    for (const Support& s : supports_) {
        const double z[3] = {grounds_[s.contact[0]].z, grounds_[s.contact[1]].z,
                             grounds_[s.contact[2]].z};
        if (!std::isfinite(z[0]) || !std::isfinite(z[1]) || !std::isfinite(z[2])) continue;
        const double c = s.wc[0] * z[0] + s.wc[1] * z[1] + s.wc[2] * z[2];
        if (best && c > best->c + 1e-9 * (1 + std::abs(best->c))) continue;  // before a and b
        const double a = s.wa[0] * z[0] + s.wa[1] * z[1] + s.wa[2] * z[2];
        const double b = s.wb[0] * z[0] + s.wb[1] * z[1] + s.wb[2] * z[2];
        double clearance = 0;
        if (!Beats(a, b, c, best) || !Feasible(grounds_, {0, 0}, a, b, c, clearance)) continue;
        best = RestPlane{a, b, c, clearance, s.contact[0], s.contact[1], s.contact[2]};
    }
    if (!best) return std::nullopt;
    return PoseOf(*best, heading);
}

size_t Body::memory_bytes() const {
    return sizeof(Body) + footprint_.contacts.capacity() * sizeof(Vec2) +
           sessions_.capacity() * sizeof(Session) + at_.capacity() * sizeof(Vec2) +
           grounds_.capacity() * sizeof(Vec3) + supports_.capacity() * sizeof(Support);
}

void Body::Follow(const Locator& locator, Vec2 origin, double heading, BodyAnswer& answer) {
    if (footprint_.contacts.empty()) {
        at_.assign(1, origin);
    } else {
        ContactPositions(footprint_, origin, heading, at_);
    }
    FollowAt(locator, at_, heading, answer);
}

void Body::Begin(BodyAnswer& answer) {
    answer.contacts.clear();
    answer.pose.reset();
    answer.disk.reset();
    answer.blocked_contact.reset();
    answer.tests = 0;
    grounds_.clear();
}

void Body::AddContact(size_t i, const LocateResult& r, BodyAnswer& answer) {
    answer.tests += r.cost.triangle_tests;
    if (r.status == LocateStatus::kBlocked && !answer.blocked_contact) {
        answer.blocked_contact = static_cast<uint32_t>(i);
    }
    // The body's frame: the contact's offset, and its ground.
    const Vec2 offset = footprint_.contacts.empty() ? Vec2{0, 0} : footprint_.contacts[i];
    grounds_.push_back({offset.x, offset.y, r.status == LocateStatus::kOk ? r.height : kNaN});
    answer.contacts.push_back(r);
}

void Body::Finish(const Terrain& terrain, std::span<const Vec2> at, double heading,
                  BodyAnswer& answer) const {
    if (answer.blocked_contact) return;  // the body's move is blocked: no new pose
    if (footprint_.contacts.empty()) {
        const LocateResult& centre = answer.contacts.front();
        if (centre.status == LocateStatus::kOk && centre.triangle != kNoTriangle) {
            answer.disk = HighestUnderDisk(terrain, centre.triangle, at[0], footprint_.radius);
        }
        return;
    }
    answer.pose = Rest(0);  // in the body's frame: x forward, y left
    if (answer.pose) {
        // The normal from the body's frame into the one whose x is the heading's zero.
        const double c = std::cos(heading), s = std::sin(heading);
        const Vec3 n = answer.pose->normal;
        answer.pose->normal = {n.x * c - n.y * s, n.x * s + n.y * c, n.z};
    }
}

}  // namespace terrain
