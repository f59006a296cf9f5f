#include "load_editor.h"

#include <random>
#include <thread>

#include "terrain/client/client_error.h"
#include "terrain/edit.h"

namespace terrain::load {

v1::EditTerrainResponse Editor::Send(const v1::EditTerrainRequest& request) {
    // A replica killed or behind: the same edit id again, through the balancer to another
    // replica; the id makes the retry apply once.
    constexpr int kAttempts = 50;
    for (int attempt = 1;; ++attempt) {
        try {
            return client_->EditTerrain(request);
        } catch (const client::ClientError& error) {
            const bool transient = error.code() == grpc::StatusCode::UNAVAILABLE ||
                                   error.code() == grpc::StatusCode::DEADLINE_EXCEEDED;
            if (!transient || attempt == kAttempts) throw;
            ++retries_;
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
    }
}

void Editor::Run(Clock::time_point from, Clock::time_point to) {
    std::mt19937_64 rng(spec_.seed * 31 + 7);
    std::uniform_real_distribution<double> ux(box_.min_x, box_.max_x), uy(box_.min_y, box_.max_y);
    Clock::time_point next = from;
    for (int k = 0;; ++k) {
        next += std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(spec_.edit_every_s));
        if (next >= to) return;
        std::this_thread::sleep_until(next);
        TerrainEdit edit;
        edit.operation =
            k % 2 == 0 ? TerrainEdit::Operation::kRaise : TerrainEdit::Operation::kLower;
        edit.centre = {ux(rng), uy(rng)};
        edit.radius = 20 * edge_;
        edit.falloff = 10 * edge_;
        edit.amount = 3;
        const uint64_t version = checker_.AddEdit(edit);
        v1::EditTerrainRequest request;
        request.set_operation(k % 2 == 0 ? v1::EditTerrainRequest::RAISE
                                         : v1::EditTerrainRequest::LOWER);
        request.mutable_centre()->set_x(edit.centre.x);
        request.mutable_centre()->set_y(edit.centre.y);
        request.set_radius(edit.radius);
        request.set_falloff(edit.falloff);
        request.set_amount(edit.amount);
        request.set_edit_id("tf-load-" + std::to_string(spec_.seed) + "-" + std::to_string(k));
        const Clock::time_point sent = Clock::now();
        try {
            const v1::EditTerrainResponse r = Send(request);
            const Clock::time_point answered = Clock::now();
            answer_.Record(answered - sent);
            acks_.emplace_back(version, answered);
            if (r.terrain_version() != version) {
                errors_.push_back("edit " + std::to_string(k) + " made version " +
                                  std::to_string(r.terrain_version()) + ", not " +
                                  std::to_string(version) + " (another client edits?)");
                return;
            }
        } catch (const std::exception& error) {
            errors_.push_back(std::string("EditTerrain: ") + error.what());
            return;
        }
    }
}

}  // namespace terrain::load
