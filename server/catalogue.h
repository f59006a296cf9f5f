// The datasets a server answers from: named terrains, one of them the default, swapped whole by a
// reload while calls and streams go on. A Catalogue never changes once built; LiveCatalogue holds
// the current one.
#pragma once

#include <grpcpp/support/status.h>

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "served_terrain.h"
#include "server_config.h"

namespace terrain::server {

// Where one dataset comes from: a pack folder, an input prepared at start, or (both empty) the
// bundled default terrain.
struct DatasetSource {
    std::string name;
    std::string pack_path;
    std::string terrain_path;
    // Its edit log: PACK/edits.log, or --edits-dir/NAME.edits; empty: no edits (a terrain
    // prepared at start without --edits-dir).
    std::string edit_log{};
};

// The datasets `config` names: each --pack [NAME=]PATH, each pack folder under --catalogue (named
// by its folder), or else one terrain (--terrain or the bundled default) named "default". A
// --pack without a name is named by its folder. Throws std::runtime_error for a catalogue folder
// that cannot be listed, a bad or repeated name, or no dataset at all.
[[nodiscard]] std::vector<DatasetSource> DatasetSources(const ServerConfig& config);

// Dataset names as URLs and logs carry them: 1 to 64 of [A-Za-z0-9_.-], not starting with '.'.
[[nodiscard]] bool IsValidDatasetName(std::string_view name);

struct Catalogue {
    std::map<std::string, std::shared_ptr<const ServedTerrain>, std::less<>> datasets;
    std::map<std::string, DatasetSource, std::less<>> sources;  // what a reload rereads
    std::string default_name;
    uint64_t generation = 1;  // one more for every reload that changed something

    // The dataset `name` names ("" is the default), or nullptr.
    [[nodiscard]] std::shared_ptr<const ServedTerrain> Find(std::string_view name) const;
    // The same, or NOT_FOUND naming `field` and the datasets served.
    [[nodiscard]] grpc::Status Lookup(std::string_view name, const char* field,
                                      std::shared_ptr<const ServedTerrain>& out) const;
    // "a, b (default), c".
    [[nodiscard]] std::string Names() const;
};

// A catalogue of one terrain (tests, the fuzz target, servers built in process).
[[nodiscard]] std::shared_ptr<const Catalogue> SingleDatasetCatalogue(
    std::shared_ptr<const ServedTerrain> served, std::string name = "default");

// Loads every dataset of `config`, logging each. `current`: the catalogue being replaced, whose
// packs are kept where the same folder still holds the same pack id (not reopened, so their
// streams keep their sessions). Throws (PackError, LoadError, std::runtime_error) naming the
// dataset and file; then nothing has changed.
[[nodiscard]] std::shared_ptr<const Catalogue> LoadCatalogue(const ServerConfig& config,
                                                             const Catalogue* current = nullptr);

// What a reload changed, by dataset name.
struct CatalogueChanges {
    std::vector<std::string> added, removed, replaced, unchanged;
    [[nodiscard]] bool any() const {
        return !added.empty() || !removed.empty() || !replaced.empty();
    }
};
[[nodiscard]] CatalogueChanges CompareCatalogues(const Catalogue& before, const Catalogue& after);

// The catalogue being served, swapped atomically.
class LiveCatalogue {
  public:
    explicit LiveCatalogue(std::shared_ptr<const Catalogue> catalogue)
        : current_(std::move(catalogue)) {}
    [[nodiscard]] std::shared_ptr<const Catalogue> Get() const {
        std::lock_guard lock(mutex_);
        return current_;
    }
    void Set(std::shared_ptr<const Catalogue> catalogue) {
        std::lock_guard lock(mutex_);
        current_ = std::move(catalogue);
    }
    // Held by whoever makes the next catalogue from the current one (a reload, an edit) from
    // its Get to its Set, so that neither loses the other's change. Readers never take it.
    [[nodiscard]] std::unique_lock<std::mutex> LockWriters() { return std::unique_lock(writers_); }

  private:
    std::mutex writers_;
    mutable std::mutex mutex_;
    std::shared_ptr<const Catalogue> current_;
};

}  // namespace terrain::server
