// Bodies instead of points: a footprint declared once per entity (wheels or feet as contact
// points, or a disk for an avatar's cylinder), each contact followed by its own session, the
// body's resting pose on its contacts, and the highest ground under a disk.
//
// The pose model is a rigid body under gravity: it rests on the plane through three of its
// contacts that lies lowest at its origin while no contact's ground is above it (the upper
// convex hull of the contact points, over the origin). With four wheels on uneven ground it
// rests on three of them, as a real chassis without suspension does; the fourth hangs above
// its ground by `clearance`.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "terrain/locator.h"
#include "terrain/types.h"

namespace terrain {

// In the body's frame: x forward along its heading, y to its left, plan units (metres).
struct Footprint {
    static constexpr size_t kMaxContacts = 16;
    std::vector<Vec2> contacts;  // wheels or feet; none for a disk
    double radius = 0;           // the disk's, when there are no contacts

    // Why the footprint cannot be followed, or "" when it can: one contact (a point offset
    // from the origin), or 3 to kMaxContacts around the origin (strictly inside their convex
    // hull, so that a body on ground under every contact always has a pose), all
    // finite and within `max_extent` of the origin; or none and a finite radius in
    // (0, max_extent]. Two contacts are refused: they cannot hold a rigid body up.
    [[nodiscard]] std::string Problem(double max_extent) const;
};

// Where a body's contacts stand: origin + x * forward + y * left, forward = (cos, sin)(heading)
// with heading in radians counter-clockwise from +x.
void ContactPositions(const Footprint& footprint, Vec2 origin, double heading,
                      std::vector<Vec2>& out);
[[nodiscard]] inline std::vector<Vec2> ContactPositions(const Footprint& footprint, Vec2 origin,
                                                        double heading) {
    std::vector<Vec2> out;
    ContactPositions(footprint, origin, heading, out);
    return out;
}

struct RestingPose {
    double height = 0;     // of the body's origin on its resting plane
    Vec3 normal{0, 0, 1};  // the plane's, upward unit
    // Radians: pitch > 0 nose up (the plane rises along the heading), roll > 0 when the left
    // side is higher (the body leans to its right).
    double pitch = 0, roll = 0;
    std::array<uint32_t, 3> supports{};  // the contacts it rests on
    double clearance = 0;  // the largest gap between a contact and its ground (0 on three)
};

// The pose on contact points `grounds` (plan position and ground height each) of a body whose
// origin is `origin` and heading `heading`; none when fewer than three contacts have ground or
// the origin is outside every triangle of three of them (the body would tip).
[[nodiscard]] std::optional<RestingPose> RestOn(std::span<const Vec3> grounds, Vec2 origin,
                                                double heading);

struct DiskMaximum {
    double height = 0;  // the highest ground under the disk (its triangles' planes, exactly)
    Vec2 at;            // where
    TriangleId triangle = kNoTriangle;
    uint32_t triangles = 0;  // the triangles the disk covers (each visited once)
};

// The highest ground under the disk of `radius` about `centre`, from `start` (the triangle
// under the centre): a walk over the triangles the disk overlaps, each one's maximum over its
// part of the disk (a corner inside, an edge's crossing of the circle, or the circle's point
// uphill). Ground beyond the terrain or in a void does not count.
[[nodiscard]] DiskMaximum HighestUnderDisk(const Terrain& terrain, TriangleId start, Vec2 centre,
                                           double radius);

struct BodyAnswer {
    std::vector<LocateResult> contacts;  // one per contact (a disk: its centre)
    std::optional<RestingPose> pose;     // contacts only
    std::optional<DiskMaximum> disk;     // a disk whose centre has ground
    // The first contact whose move a blocked triangle stopped; the body's move is blocked.
    std::optional<uint32_t> blocked_contact;
    uint32_t tests = 0;  // point-in-triangle tests of all its contacts
};

// One entity's body: a session per contact, each walking from its own last triangle.
class Body {
  public:
    explicit Body(Footprint footprint);

    [[nodiscard]] const Footprint& footprint() const { return footprint_; }
    // What the body holds, bytes (for session budgets): the object and its buffers, which
    // never grow after construction.
    [[nodiscard]] size_t memory_bytes() const;

    // The body at `origin`, facing `heading`, on `locator`'s terrain, into `answer` (whose
    // buffers are reused: no allocation once they have grown). The terrain's plan units are
    // the footprint's (a projected terrain).
    void Follow(const Locator& locator, Vec2 origin, double heading, BodyAnswer& answer);
    // The same with the contacts' positions given, in the terrain's units (one per contact; a
    // disk's centre): for a caller that placed them in another frame (degrees, a local frame).
    // The pose is computed in the body's own frame, from the footprint's metric offsets, so it
    // does not depend on the terrain's plan units; its normal is turned by `heading` into the
    // frame where x is the heading's zero.
    void FollowAt(const Locator& locator, std::span<const Vec2> at, double heading,
                  BodyAnswer& answer) {
        FollowWith([&](Session& s, Vec2 p) { return locator.Follow(s, p); }, locator.terrain(), at,
                   heading, answer);
    }
    // The same with each contact located by `follow(session, position)` (a server's wrapper of
    // its locator: lone raster samples, the null service), on `terrain`.
    template <typename FollowFn>
    void FollowWith(FollowFn&& follow, const Terrain& terrain, std::span<const Vec2> at,
                    double heading, BodyAnswer& answer) {
        Begin(answer);
        for (size_t i = 0; i < sessions_.size(); ++i) {
            AddContact(i, follow(sessions_[i], at[i]), answer);
        }
        Finish(terrain, at, heading, answer);
    }
    // Forgets the contacts' sessions on a triangle `stale(triangle)` says changed (an edit of
    // the terrain): those contacts are located afresh at the next update, the others walk on
    // from their triangles. Returns how many were forgotten.
    template <typename StaleFn>
    size_t ForgetSessions(StaleFn&& stale) {
        size_t forgotten = 0;
        for (Session& session : sessions_) {
            if (session.triangle != kNoTriangle && stale(session.triangle)) {
                session = Session{};
                ++forgotten;
            }
        }
        return forgotten;
    }
    [[nodiscard]] BodyAnswer Follow(const Locator& locator, Vec2 origin, double heading) {
        BodyAnswer answer;
        Follow(locator, origin, heading, answer);
        return answer;
    }

  private:
    // A triple of contacts the body may rest on (its plan triangle holds the origin), with the
    // weights of its grounds' heights that give the plane z = a x + b y + c in the body's frame.
    struct Support {
        std::array<uint8_t, 3> contact{};
        std::array<double, 3> wa{}, wb{}, wc{};
    };
    static constexpr size_t kMaxSupports = 64;  // more: RestOn's search at each update

    // The pose on grounds_, in the body's frame, as RestOn finds it (the same plane).
    [[nodiscard]] std::optional<RestingPose> Rest(double heading) const;
    void Begin(BodyAnswer& answer);
    void AddContact(size_t i, const LocateResult& located, BodyAnswer& answer);
    // The pose (contacts) or the highest ground (a disk), unless a contact was blocked.
    void Finish(const Terrain& terrain, std::span<const Vec2> at, double heading,
                BodyAnswer& answer) const;

    Footprint footprint_;
    std::vector<Session> sessions_;
    std::vector<Vec2> at_;       // scratch: the contacts' positions
    std::vector<Vec3> grounds_;  // scratch: their ground, in the body's frame
    std::vector<Support> supports_;
};

}  // namespace terrain
