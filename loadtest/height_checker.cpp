#include "height_checker.h"

#include <stdexcept>

#include "terrain/core_locators.h"

namespace terrain::load {

HeightChecker::HeightChecker(const std::string& pack, uint64_t served_pack_id)
    : pack_(OpenPack(pack)) {
    if (pack_.info.pack_id != served_pack_id) {
        throw std::runtime_error("--check-pack " + pack + " is not the served pack (its id " +
                                 std::to_string(pack_.info.pack_id) + ", served " +
                                 std::to_string(served_pack_id) + ")");
    }
    locator_ = MakeCoreLocator(NasFor(pack_.terrain), pack_.terrain);
}

std::string HeightChecker::Compare(const Answer& answer, double x, double y) const {
    if (answer.status == v1::LOCATE_STATUS_BLOCKED) return {};  // depends on the path
    const LocateResult local = locator_->Locate({x, y});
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

}  // namespace terrain::load
