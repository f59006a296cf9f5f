// TerrainAdmin.EditTerrain's work: an edit request checked and applied to a dataset's current
// terrain, written to the dataset's edit log (fsync'd) and swapped into the live catalogue as
// the dataset's next version; and the log replayed when a dataset is opened.
#pragma once

#include <grpcpp/support/status.h>

#include <memory>
#include <string>
#include <unordered_map>

#include "catalogue.h"
#include "edit_log.h"
#include "served_terrain.h"
#include "terrain/edit.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

// What every version of one dataset shares: its log and the edit ids applied (guarded by the
// LiveCatalogue's writer lock, LockWriters).
struct DatasetEdits {
    std::unique_ptr<EditLog> log;
    std::unordered_map<std::string, uint64_t> versions_by_id;
    // With an edit feed (edit_feed.h): the last feed entry this dataset applied or skipped
    // ("" before the first); the log's last record's at open.
    std::string feed_position;
    // The log holds edits made without the feed after its last fed one: a feed cannot continue
    // this dataset (the replicas would disagree).
    bool unfed_edits = false;
};

// `request` as a core edit, or INVALID_ARGUMENT naming what is wrong.
[[nodiscard]] grpc::Status ReadEdit(const v1::EditTerrainRequest& request, TerrainEdit& out);

// Opens the edit log at `log_path` for `served` and applies its edits in order: the served
// terrain at the log's last version, ready for more. A log of another pack (the pack was
// rebuilt) is moved aside to LOG.<its pack id> and a new one begun. Throws EditLogError for a
// damaged log or an edit that does not apply.
[[nodiscard]] std::unique_ptr<ServedTerrain> OpenEdits(std::unique_ptr<ServedTerrain> served,
                                                       const std::string& log_path);

// Applies `request` to its dataset in `live`: logged, then swapped in (under the writer lock,
// so that reloads and other edits wait). The answer names the new version.
[[nodiscard]] grpc::Status EditDataset(LiveCatalogue& live, const v1::EditTerrainRequest& request,
                                       v1::EditTerrainResponse& response);

// What a dataset's edit feed is keyed by: the dataset's name and the pack it serves.
struct FeedDataset {
    std::string name;
    uint64_t pack_id = 0;
};

// EditDataset's checks before an edit is published to an edit feed: the request reads as an
// edit, its dataset is served with a log. `answered` when the dataset applied its edit_id
// before (`response` says so); else `dataset` names what to publish to.
[[nodiscard]] grpc::Status CheckFeedEdit(LiveCatalogue& live, const v1::EditTerrainRequest& request,
                                         FeedDataset& dataset, bool& answered,
                                         v1::EditTerrainResponse& response);

// The feed's entry at `position` applied to `dataset`, in the feed's order: logged with its
// position and swapped in, or answered as repeated when its edit_id was applied before. Entries
// at or before the dataset's feed position are ALREADY_EXISTS; an entry for a pack no longer
// served FAILED_PRECONDITION; an unreadable one INVALID_ARGUMENT (skipped by every replica).
[[nodiscard]] grpc::Status ApplyFeedEdit(LiveCatalogue& live, const FeedDataset& dataset,
                                         const std::string& position,
                                         const v1::EditTerrainRequest& request,
                                         v1::EditTerrainResponse& response);

// Whether feed position `a` ("MS-SEQ", a Redis stream id; "" is before all) precedes `b`.
[[nodiscard]] bool FeedPositionBefore(const std::string& a, const std::string& b);

}  // namespace terrain::server
