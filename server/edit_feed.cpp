#include "edit_feed.h"

#include <hiredis/hiredis.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <stdexcept>
#include <vector>

#include "terrain/text_safety.h"
#include "terrain_edits.h"

namespace terrain::server {

// One synchronous hiredis connection.
class RedisConnection {
  public:
    using Reply = std::unique_ptr<redisReply, void (*)(void*)>;

    // Connected, or nullptr with `error` set.
    static std::unique_ptr<RedisConnection> Open(const std::string& host, int port,
                                                 std::chrono::milliseconds timeout,
                                                 std::string& error) {
        const timeval tv = ToTimeval(timeout);
        redisContext* context = redisConnectWithTimeout(host.c_str(), port, tv);
        if (context == nullptr) {
            error = "out of memory";
            return nullptr;
        }
        if (context->err != 0) {
            error = context->errstr;
            redisFree(context);
            return nullptr;
        }
        redisSetTimeout(context, tv);
        return std::unique_ptr<RedisConnection>(new RedisConnection(context));
    }
    ~RedisConnection() { redisFree(context_); }
    RedisConnection(const RedisConnection&) = delete;
    RedisConnection& operator=(const RedisConnection&) = delete;

    // The reply (possibly REDIS_REPLY_ERROR), or a null reply with `error` set when the
    // connection failed (it is then unusable).
    Reply Command(const std::vector<std::string>& arguments, std::string& error) {
        std::vector<const char*> values;
        std::vector<size_t> lengths;
        for (const std::string& a : arguments) {
            values.push_back(a.data());
            lengths.push_back(a.size());
        }
        void* reply = redisCommandArgv(context_, static_cast<int>(values.size()), values.data(),
                                       lengths.data());
        if (reply == nullptr) error = context_->errstr[0] != 0 ? context_->errstr : "no reply";
        return {static_cast<redisReply*>(reply), freeReplyObject};
    }

  private:
    explicit RedisConnection(redisContext* context) : context_(context) {}
    static timeval ToTimeval(std::chrono::milliseconds ms) {
        return {static_cast<time_t>(ms.count() / 1000),
                static_cast<suseconds_t>((ms.count() % 1000) * 1000)};
    }
    redisContext* context_;
};

namespace {

constexpr std::chrono::milliseconds kConnectTimeout{1000};
constexpr std::chrono::milliseconds kCommandTimeout{3000};  // above the tail's block
constexpr int kBlockMs = 200;
constexpr const char* kReadCount = "64";
// An edit is at most a few KiB (1,000 polygon vertices); a larger entry is not ours: skipped.
constexpr size_t kMaxEntryBytes = 1 << 20;

bool ParseUrl(const std::string& url, std::string& host, int& port) {
    constexpr std::string_view scheme = "redis://";
    if (!url.starts_with(scheme)) return false;
    const std::string rest = url.substr(scheme.size());
    const size_t colon = rest.rfind(':');
    host = colon == std::string::npos ? rest : rest.substr(0, colon);
    port = 6379;
    if (colon != std::string::npos) {
        const std::string digits = rest.substr(colon + 1);
        if (digits.empty() || digits.size() > 5 ||
            digits.find_first_not_of("0123456789") != std::string::npos) {
            return false;
        }
        port = std::stoi(digits);
    }
    return !host.empty() && port > 0 && port < 65536;
}

const char* Field(const redisReply& r) { return r.type == REDIS_REPLY_STRING ? r.str : ""; }

}  // namespace

std::string FeedStreamKey(const std::string& dataset, uint64_t pack_id) {
    char id[17];
    std::snprintf(id, sizeof id, "%016llx", static_cast<unsigned long long>(pack_id));
    return "terrain-follow:edits:" + dataset + ":" + id;
}

std::string EditFeed::ProblemWith(const std::string& url) {
    std::string host;
    int port = 0;
    if (ParseUrl(url, host, port)) return "";
    return "--edit-feed '" + EscapeForMessage(url) + "' is not redis://HOST[:PORT]";
}

EditFeed::EditFeed(LiveCatalogue& live, const std::string& url) : live_(live), url_(url) {
    if (!ParseUrl(url, host_, port_)) throw std::invalid_argument(ProblemWith(url));
}

EditFeed::~EditFeed() { Stop(); }

bool EditFeed::Connect(std::unique_ptr<RedisConnection>& connection, const char* role) {
    std::string error;
    connection = RedisConnection::Open(host_, port_, kConnectTimeout, error);
    if (!connection) {
        spdlog::warn("edit feed {}: cannot connect ({}): {}", url_, role, error);
        return false;
    }
    return true;
}

void EditFeed::Start() {
    if (Connect(tail_, "tail")) {
        RefreshTailed(true);
        for (bool got = true; got;) {
            if (!ReadOnce(0, got)) {
                tail_.reset();
                break;
            }
        }
        for (const auto& [key, tailed] : tailed_) {
            spdlog::info("edit feed {}: dataset {} at entry {}", url_, tailed.name,
                         tailed.position.empty() ? "(none)" : tailed.position);
        }
    } else {
        spdlog::warn("edit feed {}: serving the edit logs' versions until it answers", url_);
    }
    thread_ = std::thread([this] { Tail(); });
}

void EditFeed::Stop() {
    {
        std::lock_guard lock(stop_mutex_);
        stopping_ = true;
    }
    stop_signal_.notify_all();
    if (thread_.joinable()) thread_.join();
    std::map<std::pair<std::string, std::string>, Waiting> left;
    {
        std::lock_guard lock(publish_mutex_);
        stopped_ = true;
        left.swap(waiting_);
    }
    for (auto& [key, waiting] : left) {
        waiting.done({grpc::StatusCode::UNAVAILABLE,
                      "EditTerrain: the replica stopped before applying the edit (feed entry " +
                          key.second + "); retry with the same edit_id"},
                     {});
    }
}

void EditFeed::Tail() {
    std::chrono::milliseconds backoff{100};
    for (;;) {
        {
            std::unique_lock lock(stop_mutex_);
            if (stopping_) return;
        }
        ExpireWaiting();
        bool connected = tail_ != nullptr || Connect(tail_, "tail");
        if (connected) {
            RefreshTailed(false);
            bool got = false;
            connected = ReadOnce(kBlockMs, got);
            if (!connected) tail_.reset();
        }
        if (connected) {
            backoff = std::chrono::milliseconds(100);
            continue;
        }
        std::unique_lock lock(stop_mutex_);
        if (stop_signal_.wait_for(lock, backoff, [this] { return stopping_; })) return;
        backoff = std::min(backoff * 2, std::chrono::milliseconds(2000));
    }
}

void EditFeed::RefreshTailed(bool throw_on_problem) {
    const std::shared_ptr<const Catalogue> catalogue = live_.Get();
    std::map<std::string, Tailed> next;
    for (const auto& [name, served] : catalogue->datasets) {
        if (!served->edits) continue;
        const std::string key = FeedStreamKey(name, served->pack_id);
        if (const auto it = tailed_.find(key);
            it != tailed_.end() && it->second.owner == served->edits.get()) {
            next.insert(*it);
            continue;
        }
        // A dataset new to the feed thread (the start, or a reload): only the feed thread
        // changes its position from here on.
        Tailed tailed{served->edits.get(), name, served->pack_id, served->edits->feed_position};
        std::string problem;
        if (served->edits->unfed_edits) {
            problem = "its edit log " + served->edits->log->path() +
                      " ends with edits made without the feed";
        } else if (!tailed.position.empty()) {
            std::string error;
            const RedisConnection::Reply reply =
                tail_->Command({"XRANGE", key, tailed.position, tailed.position}, error);
            if (reply && reply->type == REDIS_REPLY_ARRAY && reply->elements == 0) {
                problem = "the feed no longer holds entry " + tailed.position +
                          ", the last one its log applied (the feed lost edits)";
            }
        }
        if (!problem.empty()) {
            const std::string message = "edit feed " + url_ + ": dataset " + name +
                                        " cannot follow the feed: " + problem +
                                        "; the replicas would disagree";
            if (throw_on_problem) throw std::runtime_error(message);
            spdlog::error("{}; its edits stop here", message);
            tailed.stalled = true;
        }
        next.emplace(key, std::move(tailed));
    }
    tailed_ = std::move(next);
}

bool EditFeed::ReadOnce(int block_ms, bool& got_any) {
    got_any = false;
    std::vector<std::string> keys;
    for (const auto& [key, tailed] : tailed_) {
        if (!tailed.stalled) keys.push_back(key);
    }
    if (keys.empty()) {
        if (block_ms > 0) {
            std::unique_lock lock(stop_mutex_);
            stop_signal_.wait_for(lock, std::chrono::milliseconds(block_ms),
                                  [this] { return stopping_; });
        }
        return true;
    }
    std::vector<std::string> command{"XREAD", "COUNT", kReadCount};
    if (block_ms > 0) {
        command.emplace_back("BLOCK");
        command.push_back(std::to_string(block_ms));
    }
    command.emplace_back("STREAMS");
    command.insert(command.end(), keys.begin(), keys.end());
    for (const std::string& key : keys) {
        const std::string& position = tailed_[key].position;
        command.push_back(position.empty() ? "0-0" : position);
    }
    std::string error;
    const RedisConnection::Reply reply = tail_->Command(command, error);
    if (!reply) {
        spdlog::warn("edit feed {}: read failed: {}", url_, error);
        return false;
    }
    if (reply->type == REDIS_REPLY_NIL) return true;
    if (reply->type != REDIS_REPLY_ARRAY) {
        spdlog::error("edit feed {}: XREAD: {}", url_,
                      reply->type == REDIS_REPLY_ERROR ? reply->str : "unexpected reply");
        return false;
    }
    for (size_t s = 0; s < reply->elements; ++s) {
        const redisReply& stream = *reply->element[s];
        if (stream.type != REDIS_REPLY_ARRAY || stream.elements != 2) continue;
        const auto it = tailed_.find(Field(*stream.element[0]));
        if (it == tailed_.end()) continue;
        Tailed& tailed = it->second;
        const redisReply& entries = *stream.element[1];
        for (size_t e = 0; e < entries.elements; ++e) {
            const redisReply& entry = *entries.element[e];
            if (entry.type != REDIS_REPLY_ARRAY || entry.elements != 2) continue;
            const std::string position = Field(*entry.element[0]);
            v1::EditTerrainRequest request;  // unreadable: refused below, by every replica
            const redisReply& fields = *entry.element[1];
            for (size_t f = 0; f + 1 < fields.elements; f += 2) {
                if (std::string_view(Field(*fields.element[f])) == "edit") {
                    const redisReply& value = *fields.element[f + 1];
                    if (value.len > kMaxEntryBytes ||
                        !request.ParseFromArray(value.str, static_cast<int>(value.len))) {
                        request.Clear();
                    }
                }
            }
            v1::EditTerrainResponse response;
            const grpc::Status status =
                ApplyFeedEdit(live_, {tailed.name, tailed.pack_id}, position, request, response);
            if (status.error_code() == grpc::StatusCode::UNAVAILABLE) {
                // This replica's log cannot be written: it stops here and tries again.
                spdlog::error("edit feed {}: entry {} of dataset {} not applied: {}", url_,
                              position, tailed.name, status.error_message());
                return false;
            }
            got_any = true;
            tailed.position = position;
            if (!status.ok() && status.error_code() != grpc::StatusCode::ALREADY_EXISTS) {
                spdlog::warn("edit feed {}: entry {} of dataset {} skipped: {}", url_, position,
                             tailed.name, status.error_message());
            }
            Answer(it->first, position, status, response);
        }
    }
    return true;
}

void EditFeed::Publish(const std::string& dataset, uint64_t pack_id,
                       const v1::EditTerrainRequest& request, Done done) {
    grpc::Status failure;
    {
        std::lock_guard lock(publish_mutex_);
        if (stopped_) {
            failure = {grpc::StatusCode::UNAVAILABLE, "EditTerrain: the replica is stopping"};
        } else if (waiting_.size() >= kMaxWaiting) {
            failure = {grpc::StatusCode::RESOURCE_EXHAUSTED,
                       "EditTerrain: " + std::to_string(kMaxWaiting) +
                           " edits are waiting for the edit feed; retry later"};
        } else if (!publish_ && !Connect(publish_, "publish")) {
            failure = {grpc::StatusCode::UNAVAILABLE,
                       "EditTerrain: the edit feed " + url_ + " does not answer; not applied"};
        } else {
            v1::EditTerrainRequest named = request;
            named.set_dataset(dataset);
            const std::string key = FeedStreamKey(dataset, pack_id);
            std::string error;
            const RedisConnection::Reply reply =
                publish_->Command({"XADD", key, "*", "edit", named.SerializeAsString()}, error);
            if (reply && reply->type == REDIS_REPLY_STRING) {
                waiting_.emplace(
                    std::pair{key, std::string(reply->str, reply->len)},
                    Waiting{std::move(done), std::chrono::steady_clock::now() + kApplyTimeout});
                return;
            }
            if (!reply) publish_.reset();
            failure = {
                grpc::StatusCode::UNAVAILABLE,
                "EditTerrain: publishing to the edit feed " + url_ + " failed (" +
                    (reply ? std::string(reply->str ? reply->str : "unexpected reply") : error) +
                    "); it may have been published: retry with the same edit_id"};
        }
    }
    done(failure, {});
}

void EditFeed::Answer(const std::string& key, const std::string& position,
                      const grpc::Status& status, const v1::EditTerrainResponse& response) {
    Done done;
    {
        std::lock_guard lock(publish_mutex_);
        const auto it = waiting_.find({key, position});
        if (it == waiting_.end()) return;  // published by another replica
        done = std::move(it->second.done);
        waiting_.erase(it);
    }
    done(status, response);
}

void EditFeed::ExpireWaiting() {
    std::vector<std::pair<std::string, Done>> expired;
    {
        std::lock_guard lock(publish_mutex_);
        const auto now = std::chrono::steady_clock::now();
        for (auto it = waiting_.begin(); it != waiting_.end();) {
            if (it->second.deadline <= now) {
                expired.emplace_back(it->first.second, std::move(it->second.done));
                it = waiting_.erase(it);
            } else {
                ++it;
            }
        }
    }
    for (auto& [position, done] : expired) {
        done({grpc::StatusCode::DEADLINE_EXCEEDED,
              "EditTerrain: published as feed entry " + position +
                  " but not applied by this "
                  "replica within " +
                  std::to_string(kApplyTimeout.count()) +
                  " s (its feed reader is behind or disconnected); retry with the same edit_id"},
             {});
    }
}

}  // namespace terrain::server
