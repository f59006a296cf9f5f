// What a load run checks an answer against: one update's answer (from a result row or a row of
// columns) and the local copy of the served pack.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "terrain/client/terrain_client.h"
#include "terrain/edit.h"
#include "terrain/locator.h"
#include "terrain/pack.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::load {

// One update's answer, from a result row or from a row of columns.
struct Answer {
    uint64_t entity_id = 0, sequence = 0;
    v1::LocateStatus status = v1::LOCATE_STATUS_UNSPECIFIED;
    double height = 0;
    uint32_t triangle = client::kNoTriangleColumn;
    uint32_t tests = 0;
    // A body's contacts and pose: valid while the result it came from is (the callback).
    const v1::BodyResult* body = nullptr;
    // The terrain version it names (its triangle's; 0 without one: edits that raise or lower
    // keep every answer's status, so version 0 checks those).
    uint64_t terrain_version = 0;

    static Answer Of(const v1::EntityResult& r) {
        return {r.entity_id(),
                r.sequence(),
                r.status(),
                r.height(),
                r.has_triangle() ? r.triangle().triangle() : client::kNoTriangleColumn,
                r.tests(),
                r.has_body() ? &r.body() : nullptr,
                r.has_triangle() ? r.triangle().terrain_version() : 0};
    }
};

// Everything the local copy of the pack says about a point, to compare with an answer.
class HeightChecker {
  public:
    // Throws std::runtime_error when the pack is not the served one (its id differs) or the
    // served one has been edited (its terrain version is not 0: the pack holds version 0).
    HeightChecker(const std::string& pack, uint64_t served_pack_id, uint64_t served_version);
    // An empty string when the answer agrees with the local terrain of the version it names,
    // else what differs.
    [[nodiscard]] std::string Compare(const Answer& answer, double x, double y) const;
    // The next version: the latest with `edit` applied, as the server applies it. Returns its
    // number. Thread-safe with Compare.
    uint64_t AddEdit(const TerrainEdit& edit);
    // The same for a body on `contacts` (metres, its frame) at (x, y) facing `heading`: every
    // contact where it should stand with the pack's ground there, and the pose on them.
    [[nodiscard]] std::string CompareBody(const Answer& answer, std::span<const Vec2> contacts,
                                          double x, double y, double heading) const;

  private:
    struct Version {
        Terrain terrain;
        std::unique_ptr<Locator> locator;  // over `terrain`: a Version never moves
    };
    [[nodiscard]] std::shared_ptr<const Version> VersionOf(uint64_t version) const;

    OpenedPack pack_;
    mutable std::mutex mutex_;
    std::vector<std::shared_ptr<const Version>> versions_;  // by number, 0 the pack's
};

}  // namespace terrain::load
