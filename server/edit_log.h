// A dataset's edit log: an append-only file of the edits made to it while served, replayed when
// the dataset is opened. Each record is written with one write(2) and fdatasync'd before the
// edit is answered, so a crash leaves every answered edit whole; one cut short by the crash (the
// file's last record, never answered) is cut off when the log is next opened.
//
// Layout: "TFEDITS1", the pack id it applies to (8 bytes little-endian), then records of a
// payload length (4 bytes), the payload's XXH3-64 (8 bytes) and the payload (a v1::LoggedEdit).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "terrain/v1/terrain.pb.h"

namespace terrain::server {

class EditLogError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

class EditLog {
  public:
    // Reads the log at `path` (none yet: no records) of the pack `pack_id` into `records`, in
    // order, and opens it for appending (created at the first Append). A record cut short or
    // failing its checksum at the end of the file is cut off (when the file can be written).
    // Throws EditLogError for a log of another pack, or damage before the last record.
    EditLog(std::string path, uint64_t pack_id, std::vector<v1::LoggedEdit>& records);
    ~EditLog();
    EditLog(const EditLog&) = delete;
    EditLog& operator=(const EditLog&) = delete;

    // Appends `record` and waits until it is on disk. Throws EditLogError (nothing is appended
    // that a later open would read: a partial record is cut off then).
    void Append(const v1::LoggedEdit& record);

    [[nodiscard]] const std::string& path() const { return path_; }
    [[nodiscard]] uint64_t bytes() const { return bytes_; }

  private:
    void Create();

    const std::string path_;
    const uint64_t pack_id_;
    int fd_ = -1;
    bool exists_ = false;  // the file was there at open (Create must not replace it)
    uint64_t bytes_ = 0;   // the file's length after its last whole record
};

}  // namespace terrain::server
