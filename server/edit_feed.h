// Edits shared by replicas through Redis streams (tf-server --edit-feed redis://HOST:PORT).
//
// Every replica publishes the edits it is sent to one stream per dataset and pack
// (terrain-follow:edits:NAME:PACKID, XADD), and applies every stream's entries in the stream's
// order (XREAD on a thread of its own), each logged with its entry id in the replica's own edit
// log. An edit is answered once the replica that took it has applied it, so its answer's version
// is the one every replica gives that edit. Entries the replicas cannot apply (a repeated
// edit_id, an unreadable edit) are skipped by all alike, so the versions agree. A replica
// restarted replays its log and reads on from the entry its log ends with.
#pragma once

#include <grpcpp/support/status.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>

#include "catalogue.h"
#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

class RedisConnection;

class EditFeed {
  public:
    using Done = std::function<void(const grpc::Status&, const v1::EditTerrainResponse&)>;

    // `url`: redis://HOST:PORT. `live` outlives the feed. Nothing connects yet.
    EditFeed(LiveCatalogue& live, const std::string& url);
    ~EditFeed();  // Stop()
    EditFeed(const EditFeed&) = delete;
    EditFeed& operator=(const EditFeed&) = delete;

    // The problem with `url`, or "" when it can be used.
    [[nodiscard]] static std::string ProblemWith(const std::string& url);

    // Applies what the feed holds beyond the datasets' logs, then tails it on a thread. Throws
    // std::runtime_error for a dataset the feed cannot continue: its log has edits made without
    // the feed, or ends with an entry the feed no longer holds (the replicas would disagree). An
    // unreachable feed is logged and retried: the replica serves its logs' versions meanwhile.
    void Start();
    // Stops tailing; edits still waiting are answered UNAVAILABLE, later ones too. Idempotent.
    void Stop();

    // Publishes `request` (checked by CheckFeedEdit) to `dataset`'s stream; `done` is called
    // once this replica has applied it (on the feed's thread), or at once on failure.
    void Publish(const std::string& dataset, uint64_t pack_id,
                 const v1::EditTerrainRequest& request, Done done);

    // How long an edit published here may wait to be applied here.
    static constexpr std::chrono::seconds kApplyTimeout{10};
    // Edits published here and not yet applied, at most.
    static constexpr size_t kMaxWaiting = 256;

  private:
    struct Tailed {
        const void* owner = nullptr;  // the DatasetEdits whose position this is
        std::string name;
        uint64_t pack_id = 0;
        std::string position;
        bool stalled = false;  // refused: not read (logged once)
    };
    struct Waiting {
        Done done;
        std::chrono::steady_clock::time_point deadline;
    };

    void Tail();
    // Reads once (blocking up to `block_ms`; 0: not at all) and applies what came; false when
    // the connection failed.
    bool ReadOnce(int block_ms, bool& got_any);
    // The datasets to tail from the live catalogue; throws (Start) or stalls a dataset its
    // feed cannot continue.
    void RefreshTailed(bool throw_on_problem);
    void Answer(const std::string& key, const std::string& position, const grpc::Status& status,
                const v1::EditTerrainResponse& response);
    void ExpireWaiting();
    bool Connect(std::unique_ptr<RedisConnection>& connection, const char* role);

    LiveCatalogue& live_;
    std::string host_;
    int port_ = 0;
    std::string url_;

    std::unique_ptr<RedisConnection> tail_;  // the feed thread's only
    std::map<std::string, Tailed> tailed_;   // by stream key; the feed thread's only

    std::mutex publish_mutex_;  // the publishing connection and the waiting edits
    std::unique_ptr<RedisConnection> publish_;
    std::map<std::pair<std::string, std::string>, Waiting> waiting_;  // by key and position
    bool stopped_ = false;

    std::mutex stop_mutex_;
    std::condition_variable stop_signal_;
    bool stopping_ = false;
    std::thread thread_;
};

// The stream of `dataset` at pack `pack_id`.
[[nodiscard]] std::string FeedStreamKey(const std::string& dataset, uint64_t pack_id);

}  // namespace terrain::server
