#include "reloader.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <exception>
#include <utility>

namespace terrain::server {
namespace {

std::string Join(const std::vector<std::string>& names) {
    std::string text;
    for (const std::string& name : names) text += (text.empty() ? "" : ",") + name;
    return text.empty() ? "-" : text;
}

}  // namespace

Reloader::Reloader(ServerConfig config, LiveCatalogue& live)
    : config_(std::move(config)), live_(live) {}

Reloader::~Reloader() {
    // Not under mutex_: a running reload takes it as it ends. No Start runs any more.
    if (thread_.joinable()) thread_.join();
}

bool Reloader::Start(Done done) {
    std::lock_guard lock(mutex_);
    if (running_) return false;
    running_ = true;
    if (thread_.joinable()) thread_.join();  // the last reload, finished
    thread_ = std::thread([this, done = std::move(done)] {
        v1::ReloadResponse response;
        const grpc::Status status = Run(response);
        {
            // Done before it is answered: a client that reloads again on the answer is not
            // refused as if this one still ran.
            std::lock_guard finished(mutex_);
            running_ = false;
        }
        done(status, response);
    });
    return true;
}

grpc::Status Reloader::Run(v1::ReloadResponse& response) {
    const auto start = std::chrono::steady_clock::now();
    // Edits wait for the reload (and it for them): each makes the next catalogue from the last.
    std::unique_lock writers = live_.LockWriters();
    const std::shared_ptr<const Catalogue> before = live_.Get();
    std::shared_ptr<const Catalogue> after;
    try {
        after = LoadCatalogue(config_, before.get());
    } catch (const std::exception& error) {
        spdlog::error("reload failed, still serving generation {}: {}", before->generation,
                      error.what());
        response.set_generation(before->generation);
        return {grpc::StatusCode::FAILED_PRECONDITION,
                std::string("reload failed, nothing changed: ") + error.what()};
    }
    live_.Set(after);
    const CatalogueChanges changes = CompareCatalogues(*before, *after);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    spdlog::info(
        "reloaded in {:.2f} s: generation {}, added {}, removed {}, replaced {}, unchanged {}",
        seconds, after->generation, Join(changes.added), Join(changes.removed),
        Join(changes.replaced), Join(changes.unchanged));
    response.set_generation(after->generation);
    for (const std::string& name : changes.added) response.add_added(name);
    for (const std::string& name : changes.removed) response.add_removed(name);
    for (const std::string& name : changes.replaced) response.add_replaced(name);
    for (const std::string& name : changes.unchanged) response.add_unchanged(name);
    response.set_seconds(seconds);
    return grpc::Status::OK;
}

}  // namespace terrain::server
