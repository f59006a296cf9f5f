#include "edit_log.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace terrain::server {
namespace {

constexpr char kMagic[8] = {'T', 'F', 'E', 'D', 'I', 'T', 'S', '1'};
constexpr size_t kHeaderBytes = 16, kRecordHeaderBytes = 12;
constexpr uint32_t kMaxRecordBytes = 1u << 24;  // an edit request is at most the message limit

uint64_t Load64(const char* p) {
    uint64_t v = 0;
    for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(p[i]);
    return v;
}
uint32_t Load32(const char* p) {
    uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(p[i]);
    return v;
}
void Store64(std::string& out, uint64_t v) {
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void Store32(std::string& out, uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

std::string Errno(const std::string& what, const std::string& path) {
    return "edit log " + path + ": " + what + ": " + std::strerror(errno);
}

// Writes all of `data` at the file's end.
bool WriteAll(int fd, const std::string& data) {
    size_t done = 0;
    while (done < data.size()) {
        const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return false;
        done += static_cast<size_t>(n);
    }
    return true;
}

}  // namespace

EditLog::EditLog(std::string path, uint64_t pack_id, std::vector<v1::LoggedEdit>& records)
    : path_(std::move(path)), pack_id_(pack_id) {
    records.clear();
    std::ifstream in(path_, std::ios::binary);
    if (!in) return;  // no log yet
    const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (data.size() < kHeaderBytes) {
        // A header cut short: the crash came while the log was being made; nothing was logged.
        if (std::memcmp(data.data(), kMagic, std::min(data.size(), sizeof kMagic)) != 0) {
            throw EditLogError("edit log " + path_ + ": not an edit log");
        }
        std::filesystem::remove(path_);
        return;
    }
    if (std::memcmp(data.data(), kMagic, sizeof kMagic) != 0) {
        throw EditLogError("edit log " + path_ + ": not an edit log");
    }
    if (const uint64_t logged = Load64(data.data() + 8); logged != pack_id_) {
        char text[120];
        std::snprintf(text, sizeof text, "of pack %016llx, not of the served pack %016llx",
                      static_cast<unsigned long long>(logged),
                      static_cast<unsigned long long>(pack_id_));
        throw EditLogError("edit log " + path_ + ": " + text);
    }
    size_t at = kHeaderBytes;
    while (at < data.size()) {
        const size_t left = data.size() - at;
        bool whole = left >= kRecordHeaderBytes;
        uint32_t length = 0;
        if (whole) {
            length = Load32(data.data() + at);
            whole = length <= kMaxRecordBytes && left - kRecordHeaderBytes >= length;
        }
        v1::LoggedEdit record;
        if (whole) {
            const char* payload = data.data() + at + kRecordHeaderBytes;
            whole = XXH3_64bits(payload, length) == Load64(data.data() + at + 4) &&
                    record.ParseFromArray(payload, static_cast<int>(length));
        }
        if (!whole) {
            // Only the last record may be cut short: it was being written when the server died
            // (the file may then end in zeros the crash left where its data was to go).
            const size_t end = length <= kMaxRecordBytes ? at + kRecordHeaderBytes + length : 0;
            const bool zeros = std::all_of(data.begin() + static_cast<std::ptrdiff_t>(at),
                                           data.end(), [](char c) { return c == 0; });
            if (left >= kRecordHeaderBytes && end < data.size() && !zeros) {
                throw EditLogError("edit log " + path_ + ": damaged at byte " + std::to_string(at) +
                                   " with " + std::to_string(data.size() - end) +
                                   " bytes after it");
            }
            break;
        }
        records.push_back(std::move(record));
        at += kRecordHeaderBytes + length;
    }
    bytes_ = at;
    exists_ = true;
    fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
    if (fd_ >= 0 && at < data.size()) {
        // Cut the torn record off, so that the next append follows the last whole one.
        if (::ftruncate(fd_, static_cast<off_t>(at)) != 0 || ::fdatasync(fd_) != 0) {
            throw EditLogError(Errno("cutting off a torn record", path_));
        }
    }
}

EditLog::~EditLog() {
    if (fd_ >= 0) ::close(fd_);
}

void EditLog::Create() {
    // Written whole under a temporary name and renamed: a log exists only with its header.
    const std::string temporary = path_ + ".new";
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw EditLogError(Errno("cannot create", temporary));
    std::string header(kMagic, sizeof kMagic);
    Store64(header, pack_id_);
    const bool ok = WriteAll(fd, header) && ::fdatasync(fd) == 0;
    ::close(fd);
    if (!ok) throw EditLogError(Errno("cannot write", temporary));
    if (std::rename(temporary.c_str(), path_.c_str()) != 0) {
        throw EditLogError(Errno("cannot rename", temporary));
    }
    // The rename itself made durable: sync the folder.
    const std::string folder = std::filesystem::path(path_).parent_path().string();
    const int dir = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY);
    if (dir >= 0) {
        (void)::fsync(dir);
        ::close(dir);
    }
    fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
    if (fd_ < 0) throw EditLogError(Errno("cannot open", path_));
    bytes_ = kHeaderBytes;
}

void EditLog::Append(const v1::LoggedEdit& record) {
    if (fd_ < 0) {
        // A log that exists and cannot be opened for writing is never replaced: its records
        // are edits already answered.
        if (exists_) throw EditLogError(Errno("cannot open for appending", path_));
        Create();
    }
    std::string payload;
    if (!record.SerializeToString(&payload) || payload.size() > kMaxRecordBytes) {
        throw EditLogError("edit log " + path_ + ": an edit too large to log");
    }
    std::string out;
    out.reserve(kRecordHeaderBytes + payload.size());
    Store32(out, static_cast<uint32_t>(payload.size()));
    Store64(out, XXH3_64bits(payload.data(), payload.size()));
    out += payload;
    if (!WriteAll(fd_, out) || ::fdatasync(fd_) != 0) {
        // The file may hold part of the record: cut it back so that nothing half written
        // follows the next record (the next open would cut it off too).
        const std::string error = Errno("cannot append", path_);
        (void)::ftruncate(fd_, static_cast<off_t>(bytes_));
        throw EditLogError(error);
    }
    bytes_ += out.size();
}

}  // namespace terrain::server
