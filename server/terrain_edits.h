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

}  // namespace terrain::server
