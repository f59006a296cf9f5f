#include "client_accounts.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace terrain::server {
namespace {

// Adds n to `used` unless that passes `limit` (0: none); returns whether it was added.
bool TryAdd(std::atomic<uint64_t>& used, uint64_t n, uint64_t limit) {
    if (limit == 0) {
        used.fetch_add(n, std::memory_order_relaxed);
        return true;
    }
    uint64_t now = used.load(std::memory_order_relaxed);
    do {
        if (now + n > limit) return false;
    } while (!used.compare_exchange_weak(now, now + n, std::memory_order_relaxed));
    return true;
}

void Sub(std::atomic<uint64_t>& used, uint64_t n) { used.fetch_sub(n, std::memory_order_relaxed); }

constexpr std::chrono::milliseconds kFullServerRetry{1000};

}  // namespace

bool TokenBucket::Take(uint64_t n, Clock::time_point now) {
    if (rate_ == 0) return true;
    std::lock_guard lock(mu_);
    const double rate = static_cast<double>(rate_);
    if (last_ != Clock::time_point{}) {
        const double seconds = std::chrono::duration<double>(now - last_).count();
        tokens_ = std::min(rate, tokens_ + std::max(seconds, 0.0) * rate);
    }
    last_ = now;
    if (tokens_ < static_cast<double>(n)) return false;
    tokens_ -= static_cast<double>(n);
    return true;
}

std::chrono::milliseconds TokenBucket::WaitFor(uint64_t n) const {
    if (rate_ == 0) return std::chrono::milliseconds(0);
    std::lock_guard lock(mu_);
    const double missing = static_cast<double>(n) - tokens_;
    if (missing <= 0) return std::chrono::milliseconds(0);
    return std::chrono::milliseconds(
        static_cast<int64_t>(std::ceil(1000.0 * missing / static_cast<double>(rate_))));
}

ClientAccount::ClientAccount(ClientAccounts& accounts, std::string identity)
    : accounts_(accounts),
      identity_(std::move(identity)),
      bucket_(accounts.limits_.max_client_updates_per_second) {}

std::optional<Refusal> ClientAccount::TryOpenStream() {
    if (!TryAdd(streams_, 1, accounts_.limits_.max_client_streams)) {
        return accounts_.Refuse(Limit::kClientStreams, accounts_.limits_.max_client_streams, true,
                                kFullServerRetry);
    }
    return std::nullopt;
}

void ClientAccount::CloseStream() { Sub(streams_, 1); }

std::optional<Refusal> ClientAccount::TryAddSessions(uint64_t count) {
    ClientAccounts& a = accounts_;
    if (!TryAdd(sessions_, count, a.max_client_sessions_)) {
        return a.Refuse(Limit::kClientSessions, a.limits_.max_client_session_bytes, false);
    }
    if (!TryAdd(a.sessions_, count, a.max_sessions_)) {
        Sub(sessions_, count);
        return a.Refuse(Limit::kSessions, a.limits_.max_session_bytes, true, kFullServerRetry);
    }
    a.metrics_.AddSessions(static_cast<int64_t>(count));
    return std::nullopt;
}

void ClientAccount::ReleaseSessions(uint64_t count) {
    if (count == 0) return;
    Sub(sessions_, count);
    Sub(accounts_.sessions_, count);
    accounts_.metrics_.AddSessions(-static_cast<int64_t>(count));
}

std::optional<Refusal> ClientAccount::TryStartUnary() {
    ClientAccounts& a = accounts_;
    if (!TryAdd(unary_, 1, a.limits_.max_client_unary_calls)) {
        return a.Refuse(Limit::kClientUnaryCalls, a.limits_.max_client_unary_calls, true,
                        kFullServerRetry);
    }
    if (!TryAdd(a.unary_, 1, a.limits_.max_unary_calls)) {
        Sub(unary_, 1);
        return a.Refuse(Limit::kUnaryCalls, a.limits_.max_unary_calls, true, kFullServerRetry);
    }
    return std::nullopt;
}

void ClientAccount::EndUnary() {
    Sub(unary_, 1);
    Sub(accounts_.unary_, 1);
}

std::optional<Refusal> ClientAccount::TryHoldAnswer(uint64_t bytes) {
    ClientAccounts& a = accounts_;
    if (!TryAdd(pending_, bytes, a.limits_.max_client_pending_bytes)) {
        return a.Refuse(Limit::kClientPendingBytes, a.limits_.max_client_pending_bytes, true,
                        kFullServerRetry);
    }
    if (!TryAdd(a.pending_, bytes, a.limits_.max_pending_bytes)) {
        Sub(pending_, bytes);
        return a.Refuse(Limit::kPendingBytes, a.limits_.max_pending_bytes, true, kFullServerRetry);
    }
    a.metrics_.AddPendingBytes(static_cast<int64_t>(bytes));
    return std::nullopt;
}

void ClientAccount::ReleaseAnswer(uint64_t bytes) {
    Sub(pending_, bytes);
    Sub(accounts_.pending_, bytes);
    accounts_.metrics_.AddPendingBytes(-static_cast<int64_t>(bytes));
}

std::optional<Refusal> ClientAccount::TryUpdates(uint64_t count) {
    ClientAccounts& a = accounts_;
    const auto now = TokenBucket::Clock::now();
    if (!bucket_.Take(count, now)) {
        return a.Refuse(Limit::kClientUpdatesPerSecond, a.limits_.max_client_updates_per_second,
                        true, std::max(bucket_.WaitFor(count), std::chrono::milliseconds(1)));
    }
    if (!a.bucket_.Take(count, now)) {
        return a.Refuse(Limit::kUpdatesPerSecond, a.limits_.max_updates_per_second, true,
                        std::max(a.bucket_.WaitFor(count), std::chrono::milliseconds(1)));
    }
    return std::nullopt;
}

ClientAccounts::ClientAccounts(const ServerConfig& config, Metrics& metrics, size_t session_bytes)
    : limits_(config.limits),
      max_sessions_(config.limits.max_session_bytes / session_bytes),
      max_client_sessions_(config.limits.max_client_session_bytes / session_bytes),
      metrics_(metrics),
      bucket_(config.limits.max_updates_per_second) {}

std::shared_ptr<ClientAccount> ClientAccounts::Get(const std::string& identity) {
    std::lock_guard lock(mu_);
    Entry& entry = accounts_[identity];
    if (!entry.account) entry.account = std::make_shared<ClientAccount>(*this, identity);
    entry.last_used = Clock::now();
    metrics_.SetClients(accounts_.size());
    return entry.account;
}

void ClientAccounts::ForgetIdle(Clock::time_point now) {
    std::lock_guard lock(mu_);
    for (auto it = accounts_.begin(); it != accounts_.end();) {
        if (it->second.account.use_count() > 1) {
            it->second.last_used = now;  // in use: its linger starts when the last user goes
            ++it;
        } else if (now - it->second.last_used > kAccountLinger) {
            it = accounts_.erase(it);
        } else {
            ++it;
        }
    }
    metrics_.SetClients(accounts_.size());
}

size_t ClientAccounts::size() const {
    std::lock_guard lock(mu_);
    return accounts_.size();
}

std::optional<Refusal> ClientAccounts::Refuse(Limit limit, uint64_t value, bool retry_later,
                                              std::chrono::milliseconds retry_after) {
    metrics_.CountRefusal(limit);
    return Refusal{limit, value, retry_later, retry_after};
}

}  // namespace terrain::server
