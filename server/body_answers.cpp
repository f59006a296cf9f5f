#include "body_answers.h"

#include <cmath>
#include <string>

namespace terrain::server {

grpc::Status ReadFootprint(const v1::Footprint& proto, const ServedTerrain& served,
                           double max_extent, const std::string& field, Footprint& out) {
    auto invalid = [&](const std::string& why) {
        return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, field + ": " + why);
    };
    // Checked before copying, so a hostile footprint costs no more than the message did.
    if (static_cast<size_t>(proto.contacts_size()) > Footprint::kMaxContacts) {
        return invalid("a footprint has at most max_body_contacts = " +
                       std::to_string(Footprint::kMaxContacts) + " contact points, not " +
                       std::to_string(proto.contacts_size()));
    }
    out = Footprint{};
    for (const v1::Point2& c : proto.contacts()) out.contacts.push_back({c.x(), c.y()});
    out.radius = proto.radius();
    if (const std::string problem = out.Problem(max_extent); !problem.empty()) {
        return invalid(problem);
    }
    // A disk's radius is in plan units; in degrees it would be an ellipse.
    if (out.contacts.empty() && served.ellipsoid) {
        return invalid(
            "a disk footprint needs a projected terrain; this one is geographic "
            "(declare contact points instead)");
    }
    return grpc::Status::OK;
}

uint32_t BodyExtraUnits(const Body& body, size_t session_bytes) {
    // The body and its map node (key, pointer and bucket), in whole sessions, rounded up.
    const size_t bytes = body.memory_bytes() + sizeof(uint64_t) + 3 * sizeof(void*);
    return static_cast<uint32_t>((bytes + session_bytes - 1) / session_bytes);
}

void PlaceContacts(const Footprint& footprint, Vec2 origin, double heading,
                   const geo::FrameTransform* frame, const ServedTerrain& served,
                   std::vector<Vec2>& in_frame, std::vector<Vec2>& in_source) {
    if (footprint.contacts.empty()) {
        in_frame.assign(1, origin);
    } else {
        const geo::Ellipsoid* ellipsoid =
            frame != nullptr ? (frame->geographic() ? &frame->ellipsoid() : nullptr)
                             : (served.ellipsoid ? &*served.ellipsoid : nullptr);
        if (ellipsoid == nullptr) {
            ContactPositions(footprint, origin, heading, in_frame);  // the core's, bit for bit
        } else {
            // Metres east and north of the origin as degrees of longitude and latitude at the
            // origin's (a body is small: the scale changes across it by about 1e-5).
            ContactPositions(footprint, {0, 0}, heading, in_frame);
            const Vec2 scale = ellipsoid->MetresPerDegree(origin.y);
            for (Vec2& p : in_frame) p = {origin.x + p.x / scale.x, origin.y + p.y / scale.y};
        }
    }
    in_source = in_frame;
    if (frame != nullptr && !frame->identity()) frame->ToSource(in_source);
}

namespace {

void SetPoint(v1::Point2& out, Vec2 p) {
    out.set_x(p.x);
    out.set_y(p.y);
}

void SetNormal(v1::Vector3& out, Vec3 n) {
    out.set_x(n.x);
    out.set_y(n.y);
    out.set_z(n.z);
}

}  // namespace

void FillBody(const ServedTerrain& served, const BodyAnswer& answer, std::span<const Vec2> in_frame,
              const geo::FrameTransform* frame, double height_offset, uint32_t extra_units,
              v1::EntityResult& result, LocateResult& summary) {
    v1::BodyResult& out = *result.mutable_body();
    out.set_session_units(1 + extra_units);
    const LocateResult* first_not_ok = nullptr;
    for (size_t i = 0; i < answer.contacts.size(); ++i) {
        const LocateResult& located = answer.contacts[i];
        v1::ContactGround& contact = *out.add_contacts();
        FillGround(served, located, contact, nullptr, height_offset);
        const bool stopped = located.status == LocateStatus::kBlocked;
        const Vec2 at = !stopped           ? in_frame[i]
                        : frame != nullptr ? frame->FromSource(located.position)
                                           : located.position;
        SetPoint(*contact.mutable_position(), at);
        if (located.status != LocateStatus::kOk && first_not_ok == nullptr) {
            first_not_ok = &located;
        }
    }

    // The body's own ground: what the fields of a point's answer mean for it.
    summary = first_not_ok != nullptr ? *first_not_ok : answer.contacts.front();
    summary.cost.triangle_tests = answer.tests;
    if (answer.blocked_contact) {
        out.set_blocked_contact(*answer.blocked_contact);
        summary = answer.contacts[*answer.blocked_contact];
        summary.cost.triangle_tests = answer.tests;
        result.set_status(v1::LOCATE_STATUS_BLOCKED);
        result.set_height(std::nan(""));
    } else if (answer.pose) {
        const RestingPose& pose = *answer.pose;
        v1::BodyPose& p = *out.mutable_pose();
        p.set_height(pose.height - height_offset);
        SetNormal(*p.mutable_normal(), pose.normal);
        p.set_pitch(pose.pitch);
        p.set_roll(pose.roll);
        for (const uint32_t s : pose.supports) p.add_supports(s);
        p.set_clearance(pose.clearance);
        result.set_status(v1::LOCATE_STATUS_OK);
        result.set_height(p.height());
        *result.mutable_normal() = p.normal();
        result.set_slope_degrees(SlopeOfNormal(pose.normal) * (180.0 / M_PI));
        summary.status = LocateStatus::kOk;
    } else if (answer.disk && std::isfinite(answer.disk->height)) {
        const DiskMaximum& disk = *answer.disk;
        v1::DiskGround& d = *out.mutable_highest();
        d.set_height(disk.height - height_offset);
        SetPoint(*d.mutable_position(), frame != nullptr ? frame->FromSource(disk.at) : disk.at);
        d.mutable_triangle()->set_pack_id(served.pack_id);
        d.mutable_triangle()->set_triangle(disk.triangle);
        d.set_triangles(disk.triangles);
        // The top-level fields: the ground at the highest point, on its triangle.
        LocateResult at_top;
        at_top.status = LocateStatus::kOk;
        at_top.triangle = disk.triangle;
        at_top.position = disk.at;
        at_top.height = disk.height;
        FillGround(served, at_top, result, nullptr, height_offset);
    } else if (first_not_ok == nullptr) {
        // One contact; or a disk whose centre has ground but no triangle to walk from (a lone
        // raster sample, the null service's fixed answer): the first contact's ground.
        FillGround(served, answer.contacts.front(), result, nullptr, height_offset);
    } else {
        // No pose: a contact (or a disk's centre) has no ground.
        result.set_status(served.StatusOf(summary));
        result.set_height(std::nan(""));
    }
    result.set_tests(answer.tests);
}

}  // namespace terrain::server
