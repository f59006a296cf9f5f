#include "height_checker.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "terrain/body.h"
#include "terrain/core_locators.h"

namespace terrain::load {

HeightChecker::HeightChecker(const std::string& pack, uint64_t served_pack_id,
                             uint64_t served_version)
    : pack_(OpenPack(pack)) {
    if (pack_.info.pack_id != served_pack_id) {
        throw std::runtime_error("--check-pack " + pack + " is not the served pack (its id " +
                                 std::to_string(pack_.info.pack_id) + ", served " +
                                 std::to_string(served_pack_id) + ")");
    }
    if (served_version != 0) {
        throw std::runtime_error("--check-pack " + pack +
                                 " holds terrain version 0, and the served dataset has been "
                                 "edited (version " +
                                 std::to_string(served_version) +
                                 "): check against a server on a fresh pack");
    }
    auto first = std::make_shared<Version>();
    first->terrain = pack_.terrain;
    first->locator = MakeCoreLocator(NasFor(first->terrain), first->terrain);
    versions_.push_back(std::move(first));
}

uint64_t HeightChecker::AddEdit(const TerrainEdit& edit) {
    std::shared_ptr<const Version> latest;
    {
        std::lock_guard lock(mutex_);
        latest = versions_.back();
    }
    auto next = std::make_shared<Version>();
    next->terrain = ApplyEdit(latest->terrain, edit).terrain;
    next->locator = MakeCoreLocator(NasFor(next->terrain), next->terrain);
    std::lock_guard lock(mutex_);
    versions_.push_back(std::move(next));
    return versions_.size() - 1;
}

std::shared_ptr<const HeightChecker::Version> HeightChecker::VersionOf(uint64_t version) const {
    std::lock_guard lock(mutex_);
    return version < versions_.size() ? versions_[version] : nullptr;
}

std::string HeightChecker::Compare(const Answer& answer, double x, double y) const {
    if (answer.status == v1::LOCATE_STATUS_BLOCKED) return {};  // depends on the path
    const std::shared_ptr<const Version> version = VersionOf(answer.terrain_version);
    if (!version) {
        return "the answer names terrain version " + std::to_string(answer.terrain_version) +
               ", which no edit made";
    }
    const LocateResult local = version->locator->Locate({x, y});
    const bool ok = local.status == LocateStatus::kOk;
    const bool no_ground =
        answer.status == v1::LOCATE_STATUS_OUTSIDE || answer.status == v1::LOCATE_STATUS_NODATA;
    if ((answer.status == v1::LOCATE_STATUS_OK) != ok || (!ok && !no_ground)) {
        return "status " + std::to_string(answer.status) + " where the pack says " +
               std::to_string(static_cast<int>(local.status));
    }
    if (ok && (answer.height != local.height || answer.triangle != local.triangle)) {
        return "height " + std::to_string(answer.height) + " on triangle " +
               std::to_string(answer.triangle) + " where the pack says " +
               std::to_string(local.height) + " on " + std::to_string(local.triangle);
    }
    return {};
}

std::string HeightChecker::CompareBody(const Answer& answer, std::span<const Vec2> contacts,
                                       double x, double y, double heading) const {
    if (answer.body == nullptr) return "no body in the answer of a body's update";
    const v1::BodyResult& body = *answer.body;
    if (static_cast<size_t>(body.contacts_size()) != contacts.size()) {
        return std::to_string(body.contacts_size()) + " contacts answered for " +
               std::to_string(contacts.size());
    }
    if (answer.status == v1::LOCATE_STATUS_BLOCKED) return {};  // depends on the paths
    const Footprint footprint{{contacts.begin(), contacts.end()}, 0};
    const std::vector<Vec2> at = ContactPositions(footprint, {x, y}, heading);
    std::vector<Vec3> grounds;
    for (size_t i = 0; i < at.size(); ++i) {
        const v1::ContactGround& c = body.contacts(static_cast<int>(i));
        if (c.position().x() != at[i].x || c.position().y() != at[i].y) {
            return "contact " + std::to_string(i) + " stands elsewhere";
        }
        Answer contact{answer.entity_id,
                       answer.sequence,
                       c.status(),
                       c.height(),
                       c.has_triangle() ? c.triangle().triangle() : client::kNoTriangleColumn,
                       c.tests(),
                       nullptr,
                       c.has_triangle() ? c.triangle().terrain_version() : 0};
        if (std::string problem = Compare(contact, at[i].x, at[i].y); !problem.empty()) {
            return "contact " + std::to_string(i) + ": " + problem;
        }
        const Vec2 offset = contacts[i];
        grounds.push_back(
            {offset.x, offset.y, c.status() == v1::LOCATE_STATUS_OK ? c.height() : std::nan("")});
    }
    // The pose from the checked grounds, in the body's frame as the server computes it.
    const std::optional<RestingPose> pose = RestOn(grounds, {0, 0}, 0);
    if (pose.has_value() != body.has_pose()) {
        return body.has_pose() ? "a pose where the contacts give none" : "no pose";
    }
    if (pose &&
        std::abs(pose->height - body.pose().height()) > 1e-9 * (1 + std::abs(pose->height))) {
        return "pose height " + std::to_string(body.pose().height()) + " where the pack gives " +
               std::to_string(pose->height);
    }
    return {};
}

}  // namespace terrain::load
