#include "terrain_edits.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <utility>

#include "terrain/text_safety.h"

namespace terrain::server {
namespace {

constexpr size_t kMaxEditId = 128;
// A polygon's vertices are tested against every vertex in its reach: a bound on an edit's CPU.
constexpr size_t kMaxPolygonVertices = 1'000;

grpc::Status Invalid(const std::string& why) {
    return {grpc::StatusCode::INVALID_ARGUMENT, "EditTerrainRequest: " + why};
}

// The next version of `base`: `edited`'s terrain, with base's identity, metadata and edits.
std::unique_ptr<ServedTerrain> NextVersion(const ServedTerrain& base, EditedTerrain edited) {
    std::unique_ptr<ServedTerrain> next = MakeServedTerrain(
        std::move(edited.terrain),
        base.null_answers ? std::string(kNullLocator) : std::string(base.locator->name()),
        base.pack_id);
    next->pack_format_version = base.pack_format_version;
    next->source_path = base.source_path;
    next->SetMetadata(base.metadata);
    next->terrain_version = base.terrain_version + 1;
    auto changed = base.changed_at
                       ? std::make_shared<std::vector<uint32_t>>(*base.changed_at)
                       : std::make_shared<std::vector<uint32_t>>(base.terrain.triangle_count(), 0);
    for (const TriangleId t : edited.touched) {
        (*changed)[t] = static_cast<uint32_t>(next->terrain_version);
    }
    next->changed_at = std::move(changed);
    next->edits = base.edits;
    return next;
}

}  // namespace

grpc::Status ReadEdit(const v1::EditTerrainRequest& request, TerrainEdit& out) {
    using Op = TerrainEdit::Operation;
    switch (request.operation()) {
        case v1::EditTerrainRequest::SET:
            out.operation = Op::kSet;
            break;
        case v1::EditTerrainRequest::RAISE:
            out.operation = Op::kRaise;
            break;
        case v1::EditTerrainRequest::LOWER:
            out.operation = Op::kLower;
            break;
        case v1::EditTerrainRequest::BLOCK:
            out.operation = Op::kBlock;
            break;
        case v1::EditTerrainRequest::UNBLOCK:
            out.operation = Op::kUnblock;
            break;
        default:
            return Invalid("operation: SET, RAISE, LOWER, BLOCK or UNBLOCK");
    }
    if (request.edit_id().size() > kMaxEditId) {
        return Invalid("edit_id: at most " + std::to_string(kMaxEditId) + " bytes");
    }
    if (static_cast<size_t>(request.polygon_size()) > kMaxPolygonVertices) {
        return Invalid("polygon: at most " + std::to_string(kMaxPolygonVertices) + " vertices");
    }
    out.polygon.clear();
    for (const v1::Point2& p : request.polygon()) out.polygon.push_back({p.x(), p.y()});
    out.centre = {request.centre().x(), request.centre().y()};
    out.radius = request.radius();
    out.falloff = request.falloff();
    out.amount = request.amount();
    if (const std::string problem = out.Problem(); !problem.empty()) return Invalid(problem);
    return grpc::Status::OK;
}

std::unique_ptr<ServedTerrain> OpenEdits(std::unique_ptr<ServedTerrain> served,
                                         const std::string& log_path) {
    std::vector<v1::LoggedEdit> records;
    auto edits = std::make_shared<DatasetEdits>();
    try {
        edits->log = std::make_unique<EditLog>(log_path, served->pack_id, records);
    } catch (const EditLogError& error) {
        if (std::string(error.what()).find("not of the served pack") == std::string::npos) throw;
        // The pack was rebuilt: its edits were made to the one before. Kept aside, not lost.
        char suffix[32];
        std::snprintf(suffix, sizeof suffix, ".%016llx",
                      static_cast<unsigned long long>(served->pack_id));
        const std::string aside = log_path + ".before" + suffix;
        std::filesystem::rename(log_path, aside);
        spdlog::warn("{}; moved to {} and a new log begun", error.what(), EscapeForMessage(aside));
        edits->log = std::make_unique<EditLog>(log_path, served->pack_id, records);
    }
    served->edits = edits;
    if (records.empty()) return served;
    const auto start = std::chrono::steady_clock::now();
    std::unique_ptr<ServedTerrain> current = std::move(served);
    for (const v1::LoggedEdit& record : records) {
        TerrainEdit edit;
        if (const grpc::Status status = ReadEdit(record.edit(), edit); !status.ok()) {
            throw EditLogError("edit log " + log_path + ": version " +
                               std::to_string(record.terrain_version()) + ": " +
                               status.error_message());
        }
        if (record.terrain_version() != current->terrain_version + 1) {
            throw EditLogError("edit log " + log_path + ": version " +
                               std::to_string(record.terrain_version()) + " follows " +
                               std::to_string(current->terrain_version));
        }
        current = NextVersion(*current, ApplyEdit(current->terrain, edit));
        if (!record.edit().edit_id().empty()) {
            edits->versions_by_id[record.edit().edit_id()] = record.terrain_version();
        }
        if (record.feed_position().empty()) {
            edits->unfed_edits = true;
        } else {
            edits->feed_position = record.feed_position();
            edits->unfed_edits = false;
        }
    }
    spdlog::info("edit log {}: {} edits replayed in {:.2f} s, terrain version {}",
                 EscapeForMessage(log_path), records.size(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
                 current->terrain_version);
    return current;
}

namespace {

// The served dataset `name` (empty: the default) with an edit log, or why not.
grpc::Status FindEditable(const Catalogue& catalogue, const std::string& requested,
                          std::shared_ptr<const ServedTerrain>& served, std::string& name) {
    if (grpc::Status status = catalogue.Lookup(requested, "EditTerrainRequest.dataset", served);
        !status.ok()) {
        return status;
    }
    name = requested.empty() ? catalogue.default_name : requested;
    if (!served->edits) {
        return {grpc::StatusCode::FAILED_PRECONDITION,
                "EditTerrainRequest.dataset: dataset '" + name +
                    "' has no edit log, so its edits could not be durable: serve it from a pack "
                    "(tf-pack build, --pack) or give tf-server --edits-dir"};
    }
    return grpc::Status::OK;
}

// Answered from the ids applied before, if `request`'s is one of them.
bool AnswerRepeated(const DatasetEdits& edits, const v1::EditTerrainRequest& request,
                    v1::EditTerrainResponse& response) {
    if (request.edit_id().empty()) return false;
    const auto it = edits.versions_by_id.find(request.edit_id());
    if (it == edits.versions_by_id.end()) return false;
    response.set_terrain_version(it->second);
    response.set_repeated_edit(true);
    return true;
}

// `edit` applied to `served` (dataset `name` of `catalogue`, the live one), logged (with its
// feed position, if any) and swapped in. The caller holds the writer lock.
grpc::Status ApplyLocked(LiveCatalogue& live, const Catalogue& catalogue, const std::string& name,
                         const ServedTerrain& served, const TerrainEdit& edit,
                         const v1::EditTerrainRequest& request, const std::string& feed_position,
                         std::chrono::steady_clock::time_point start,
                         v1::EditTerrainResponse& response) {
    DatasetEdits& edits = *served.edits;
    std::unique_ptr<ServedTerrain> next;
    size_t triangles = 0;
    uint64_t heights = 0;
    try {
        EditedTerrain edited = ApplyEdit(served.terrain, edit);
        triangles = edited.touched.size();
        heights = edited.changed_heights;
        next = NextVersion(served, std::move(edited));
    } catch (const std::exception& error) {
        return {grpc::StatusCode::INTERNAL, std::string("EditTerrain: ") + error.what()};
    }
    // On disk before it is served or answered.
    v1::LoggedEdit record;
    record.set_terrain_version(next->terrain_version);
    *record.mutable_edit() = request;
    record.set_feed_position(feed_position);
    try {
        edits.log->Append(record);
    } catch (const EditLogError& error) {
        spdlog::error("edit of dataset {} not applied: {}", name, error.what());
        return {grpc::StatusCode::UNAVAILABLE,
                std::string("EditTerrain: not applied, the edit log cannot be written: ") +
                    error.what()};
    }
    if (!request.edit_id().empty()) edits.versions_by_id[request.edit_id()] = next->terrain_version;
    const uint64_t version = next->terrain_version;
    auto after = std::make_shared<Catalogue>(catalogue);
    after->datasets[name] = std::move(next);
    live.Set(std::move(after));
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    response.set_terrain_version(version);
    response.set_triangles(static_cast<uint32_t>(triangles));
    response.set_heights(heights);
    response.set_seconds(seconds);
    response.set_feed_position(feed_position);
    spdlog::info("dataset {}: edit to version {} ({} triangles, {} heights) in {:.1f} ms{}", name,
                 version, triangles, heights, seconds * 1e3,
                 feed_position.empty() ? "" : ", feed entry " + feed_position);
    return grpc::Status::OK;
}

// A feed position's two numbers; {0, 0} for "" (before every entry).
std::pair<uint64_t, uint64_t> ParsePosition(const std::string& position) {
    if (position.empty()) return {0, 0};
    const size_t dash = position.find('-');
    const uint64_t ms = std::strtoull(position.c_str(), nullptr, 10);
    const uint64_t seq =
        dash == std::string::npos ? 0 : std::strtoull(position.c_str() + dash + 1, nullptr, 10);
    return {ms, seq};
}

}  // namespace

bool FeedPositionBefore(const std::string& a, const std::string& b) {
    return ParsePosition(a) < ParsePosition(b);
}

grpc::Status EditDataset(LiveCatalogue& live, const v1::EditTerrainRequest& request,
                         v1::EditTerrainResponse& response) {
    const auto start = std::chrono::steady_clock::now();
    TerrainEdit edit;
    if (grpc::Status status = ReadEdit(request, edit); !status.ok()) return status;
    const std::unique_lock writers = live.LockWriters();
    const std::shared_ptr<const Catalogue> catalogue = live.Get();
    std::shared_ptr<const ServedTerrain> served;
    std::string name;
    if (grpc::Status status = FindEditable(*catalogue, request.dataset(), served, name);
        !status.ok()) {
        return status;
    }
    if (AnswerRepeated(*served->edits, request, response)) return grpc::Status::OK;
    return ApplyLocked(live, *catalogue, name, *served, edit, request, "", start, response);
}

grpc::Status CheckFeedEdit(LiveCatalogue& live, const v1::EditTerrainRequest& request,
                           FeedDataset& dataset, bool& answered,
                           v1::EditTerrainResponse& response) {
    answered = false;
    TerrainEdit edit;
    if (grpc::Status status = ReadEdit(request, edit); !status.ok()) return status;
    const std::unique_lock writers = live.LockWriters();
    std::shared_ptr<const ServedTerrain> served;
    if (grpc::Status status = FindEditable(*live.Get(), request.dataset(), served, dataset.name);
        !status.ok()) {
        return status;
    }
    dataset.pack_id = served->pack_id;
    answered = AnswerRepeated(*served->edits, request, response);
    return grpc::Status::OK;
}

grpc::Status ApplyFeedEdit(LiveCatalogue& live, const FeedDataset& dataset,
                           const std::string& position, const v1::EditTerrainRequest& request,
                           v1::EditTerrainResponse& response) {
    const auto start = std::chrono::steady_clock::now();
    const std::unique_lock writers = live.LockWriters();
    const std::shared_ptr<const Catalogue> catalogue = live.Get();
    std::shared_ptr<const ServedTerrain> served;
    std::string name;
    if (grpc::Status status = FindEditable(*catalogue, dataset.name, served, name); !status.ok()) {
        return status;
    }
    if (served->pack_id != dataset.pack_id) {
        return {grpc::StatusCode::FAILED_PRECONDITION,
                "EditTerrain: dataset '" + name +
                    "' was reloaded from another pack before the "
                    "edit was applied; edit the new pack"};
    }
    DatasetEdits& edits = *served->edits;
    if (!FeedPositionBefore(edits.feed_position, position)) {
        return {grpc::StatusCode::ALREADY_EXISTS, "EditTerrain: feed entry " + position +
                                                      " was applied before (at or before " +
                                                      edits.feed_position + ")"};
    }
    // Every replica skips what this one skips: the position moves on whatever the outcome,
    // but for a log that cannot be written (the entry is tried again).
    const std::string before = edits.feed_position;
    edits.feed_position = position;
    TerrainEdit edit;
    if (grpc::Status status = ReadEdit(request, edit); !status.ok()) return status;
    if (AnswerRepeated(edits, request, response)) {
        response.set_feed_position(position);
        return grpc::Status::OK;
    }
    grpc::Status status =
        ApplyLocked(live, *catalogue, name, *served, edit, request, position, start, response);
    if (status.error_code() == grpc::StatusCode::UNAVAILABLE) edits.feed_position = before;
    return status;
}

}  // namespace terrain::server
