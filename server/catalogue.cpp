#include "catalogue.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "terrain/pack.h"
#include "terrain/text_safety.h"

namespace terrain::server {
namespace {

constexpr const char* kDefaultName = "default";

std::string FolderName(const std::string& path) {
    std::filesystem::path p(path);
    if (p.filename().empty()) p = p.parent_path();  // "packs/srtm/"
    return p.filename().string();
}

// "NAME=PATH" or "PATH" (named by its folder).
DatasetSource ParsePackSpec(const std::string& spec) {
    DatasetSource source;
    const size_t equals = spec.find('=');
    if (equals != std::string::npos && IsValidDatasetName(spec.substr(0, equals))) {
        source.name = spec.substr(0, equals);
        source.pack_path = spec.substr(equals + 1);
    } else {
        source.pack_path = spec;
        source.name = FolderName(spec);
    }
    if (!IsValidDatasetName(source.name)) {
        throw std::runtime_error("--pack " + EscapeForMessage(spec) + ": '" +
                                 EscapeForMessage(source.name) +
                                 "' is not a dataset name (1 to 64 of A-Z a-z 0-9 _ . -); give "
                                 "one as NAME=PATH");
    }
    return source;
}

}  // namespace

bool IsValidDatasetName(std::string_view name) {
    if (name.empty() || name.size() > 64 || name.front() == '.') return false;
    return std::all_of(name.begin(), name.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
               c == '_' || c == '.' || c == '-';
    });
}

std::vector<DatasetSource> DatasetSources(const ServerConfig& config) {
    std::vector<DatasetSource> sources;
    for (const std::string& spec : config.packs) sources.push_back(ParsePackSpec(spec));
    if (!config.catalogue_dir.empty()) {
        std::error_code error;
        std::filesystem::directory_iterator it(config.catalogue_dir, error);
        if (error) {
            throw std::runtime_error("--catalogue " + EscapeForMessage(config.catalogue_dir) +
                                     ": " + error.message());
        }
        std::vector<DatasetSource> found;
        for (const auto& entry : it) {
            // A pack folder holds its manifest; anything else in the folder is not a dataset.
            if (!entry.is_directory() ||
                !std::filesystem::exists(entry.path() / kPackManifestFile)) {
                continue;
            }
            const std::string name = entry.path().filename().string();
            if (!IsValidDatasetName(name)) {
                spdlog::warn("--catalogue: folder '{}' is not a dataset name; skipped",
                             EscapeForMessage(name));
                continue;
            }
            found.push_back({name, entry.path().string(), ""});
        }
        std::sort(found.begin(), found.end(),
                  [](const DatasetSource& a, const DatasetSource& b) { return a.name < b.name; });
        sources.insert(sources.end(), found.begin(), found.end());
        if (found.empty() && sources.empty()) {
            throw std::runtime_error("--catalogue " + EscapeForMessage(config.catalogue_dir) +
                                     ": no pack folder in it (each dataset is a folder tf-pack "
                                     "build wrote)");
        }
    }
    if (sources.empty()) sources.push_back({kDefaultName, "", config.terrain_path});
    for (size_t i = 0; i < sources.size(); ++i) {
        for (size_t j = 0; j < i; ++j) {
            if (sources[i].name == sources[j].name) {
                throw std::runtime_error("two datasets are named '" + sources[i].name +
                                         "': name them with --pack NAME=PATH");
            }
        }
    }
    for (DatasetSource& source : sources) {
        if (!config.edits_dir.empty()) {
            source.edit_log = config.edits_dir + "/" + source.name + ".edits";
        } else if (!source.pack_path.empty()) {
            source.edit_log = source.pack_path + "/edits.log";
        }
    }
    return sources;
}

std::shared_ptr<const ServedTerrain> Catalogue::Find(std::string_view name) const {
    const auto it = datasets.find(name.empty() ? std::string_view(default_name) : name);
    return it == datasets.end() ? nullptr : it->second;
}

grpc::Status Catalogue::Lookup(std::string_view name, const char* field,
                               std::shared_ptr<const ServedTerrain>& out) const {
    out = Find(name);
    if (out) return grpc::Status::OK;
    return {grpc::StatusCode::NOT_FOUND, std::string(field) + ": no dataset '" +
                                             EscapeForMessage(std::string(name)) +
                                             "' (datasets: " + Names() + ")"};
}

std::string Catalogue::Names() const {
    std::string names;
    for (const auto& [name, served] : datasets) {
        names += (names.empty() ? "" : ", ") + name + (name == default_name ? " (default)" : "");
    }
    return names;
}

std::shared_ptr<const Catalogue> SingleDatasetCatalogue(std::shared_ptr<const ServedTerrain> served,
                                                        std::string name) {
    auto catalogue = std::make_shared<Catalogue>();
    catalogue->default_name = name;
    catalogue->sources[name] = {name, served->source_path, ""};
    catalogue->datasets[std::move(name)] = std::move(served);
    return catalogue;
}

std::shared_ptr<const Catalogue> LoadCatalogue(const ServerConfig& config,
                                               const Catalogue* current) {
    const std::vector<DatasetSource> sources = DatasetSources(config);
    auto catalogue = std::make_shared<Catalogue>();
    catalogue->default_name =
        config.default_dataset.empty() ? sources.front().name : config.default_dataset;
    for (const DatasetSource& source : sources) {
        try {
            std::shared_ptr<const ServedTerrain> kept;
            if (current != nullptr && !source.pack_path.empty()) {
                const auto it = current->sources.find(source.name);
                const std::shared_ptr<const ServedTerrain> old = current->Find(source.name);
                // The same folder still holds the same pack: keep it (its sessions stay valid).
                if (it != current->sources.end() && old &&
                    it->second.pack_path == source.pack_path &&
                    ReadPackInfo(source.pack_path).pack_id == old->pack_id) {
                    kept = old;
                }
            }
            if (!kept) {
                kept = LoadServedTerrain(source, config.locator);
                // An input prepared again into the same mesh (the same id): the old one stays.
                const std::shared_ptr<const ServedTerrain> old =
                    current != nullptr ? current->Find(source.name) : nullptr;
                if (old && old->pack_id == kept->pack_id &&
                    current->datasets.contains(source.name)) {
                    kept = old;
                }
            }
            catalogue->datasets[source.name] = std::move(kept);
        } catch (const std::exception& error) {
            throw std::runtime_error("dataset " + source.name + ": " + error.what());
        }
        catalogue->sources[source.name] = source;
    }
    if (!catalogue->datasets.contains(catalogue->default_name)) {
        throw std::runtime_error("--default-dataset '" + EscapeForMessage(catalogue->default_name) +
                                 "' is not a dataset (datasets: " + catalogue->Names() + ")");
    }
    if (current != nullptr) {
        catalogue->generation =
            current->generation + (CompareCatalogues(*current, *catalogue).any() ? 1 : 0);
    }
    return catalogue;
}

CatalogueChanges CompareCatalogues(const Catalogue& before, const Catalogue& after) {
    CatalogueChanges changes;
    for (const auto& [name, served] : after.datasets) {
        const std::shared_ptr<const ServedTerrain> old = before.Find(name);
        if (!old || !before.datasets.contains(name)) {
            changes.added.push_back(name);
        } else if (old == served) {
            changes.unchanged.push_back(name);
        } else {
            changes.replaced.push_back(name);
        }
    }
    for (const auto& [name, served] : before.datasets) {
        if (!after.datasets.contains(name)) changes.removed.push_back(name);
    }
    return changes;
}

}  // namespace terrain::server
