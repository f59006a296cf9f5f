// ClientAccounts: what each client holds (streams, sessions, unary calls, answers its peer has
// not taken, its update rate) and what all clients hold together, checked against the limits.
// A client is its token name, else its certificate subject, else its address (Caller::identity).
//
// Counts are atomics: a stream or call reserves before it takes and returns in its destructor
// or OnDone, so a count never drifts. Only the token buckets take a lock (one per client, once
// per Follow message or query).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>

#include "metrics.h"
#include "server_config.h"

namespace terrain::server {

// Updates per second with a burst of one second's worth: Take succeeds while the bucket holds
// enough tokens. rate 0: no limit.
class TokenBucket {
  public:
    using Clock = std::chrono::steady_clock;
    explicit TokenBucket(uint64_t rate) : rate_(rate), tokens_(static_cast<double>(rate)) {}
    [[nodiscard]] bool Take(uint64_t n, Clock::time_point now);
    // How long until n tokens are there (for the retry hint); 0 when they are.
    [[nodiscard]] std::chrono::milliseconds WaitFor(uint64_t n) const;

  private:
    const uint64_t rate_;
    mutable std::mutex mu_;
    double tokens_;  // guarded by mu_
    Clock::time_point last_{};
};

// What a refused request is told: which limit, at which value, and whether waiting helps.
struct Refusal {
    Limit limit;
    uint64_t value;    // the limit's configured value
    bool retry_later;  // a limit of the moment (rate, a full server), not of the request
    std::chrono::milliseconds retry_after{0};
};

class ClientAccounts;

// One client's usage. Held through shared_ptr by its streams and calls and by ClientAccounts,
// which forgets it kAccountLinger after the last of them went (so that closing every stream
// does not refill a client's token bucket).
class ClientAccount {
  public:
    ClientAccount(ClientAccounts& accounts, std::string identity);
    ClientAccount(const ClientAccount&) = delete;
    ClientAccount& operator=(const ClientAccount&) = delete;

    [[nodiscard]] const std::string& identity() const { return identity_; }

    // Each Try* reserves against this client's limit and the server's, and returns the refusal
    // (reserving nothing) when either is reached; each Release* returns what was reserved.
    [[nodiscard]] std::optional<Refusal> TryOpenStream();
    void CloseStream();
    [[nodiscard]] std::optional<Refusal> TryAddSessions(uint64_t count);
    void ReleaseSessions(uint64_t count);
    [[nodiscard]] std::optional<Refusal> TryStartUnary();
    void EndUnary();
    [[nodiscard]] std::optional<Refusal> TryHoldAnswer(uint64_t bytes);
    void ReleaseAnswer(uint64_t bytes);
    [[nodiscard]] std::optional<Refusal> TryUpdates(uint64_t count);

    [[nodiscard]] uint64_t sessions() const { return sessions_.load(); }
    [[nodiscard]] uint64_t pending_bytes() const { return pending_.load(); }

  private:
    ClientAccounts& accounts_;
    const std::string identity_;
    std::atomic<uint64_t> streams_{0}, sessions_{0}, unary_{0}, pending_{0};
    TokenBucket bucket_;
};

class ClientAccounts {
  public:
    // `metrics` counts refusals and the pending answer bytes and outlives the accounts.
    // `session_bytes`: the memory of one session, which the session budgets are divided by.
    ClientAccounts(const ServerConfig& config, Metrics& metrics, size_t session_bytes);

    using Clock = std::chrono::steady_clock;
    static constexpr std::chrono::seconds kAccountLinger{60};

    // The account of `identity`, made on first use.
    [[nodiscard]] std::shared_ptr<ClientAccount> Get(const std::string& identity);
    // Forgets the accounts no stream or call has held for kAccountLinger (the housekeeper's).
    void ForgetIdle(Clock::time_point now);
    [[nodiscard]] size_t size() const;

    // Session limits in sessions (the byte budgets over the session's size).
    [[nodiscard]] uint64_t max_sessions() const { return max_sessions_; }
    [[nodiscard]] uint64_t max_client_sessions() const { return max_client_sessions_; }

    // Server-wide totals (tests, metrics).
    [[nodiscard]] uint64_t total_sessions() const { return sessions_.load(); }
    [[nodiscard]] uint64_t total_pending_bytes() const { return pending_.load(); }
    [[nodiscard]] uint64_t total_unary_calls() const { return unary_.load(); }

  private:
    friend class ClientAccount;
    std::optional<Refusal> Refuse(Limit limit, uint64_t value, bool retry_later,
                                  std::chrono::milliseconds retry_after = {});

    const ClientLimits limits_;
    const uint64_t max_sessions_, max_client_sessions_;
    Metrics& metrics_;
    std::atomic<uint64_t> sessions_{0}, unary_{0}, pending_{0};
    TokenBucket bucket_;

    struct Entry {
        std::shared_ptr<ClientAccount> account;
        Clock::time_point last_used;  // when the map alone last held it, or when it was got
    };
    mutable std::mutex mu_;
    std::unordered_map<std::string, Entry> accounts_;  // guarded by mu_
};

}  // namespace terrain::server
