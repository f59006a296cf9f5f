#include "input_file.h"

#include <sys/stat.h>

#include <string_view>

#include "terrain/load_error.h"

namespace terrain::detail {
namespace {

// What a file of mode `mode` is, for "not a regular file (a FIFO)".
const char* KindOf(mode_t mode) {
    if (S_ISDIR(mode)) return "a folder";
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISSOCK(mode)) return "a socket";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    return "not a file";
}

// stat(), not open(): stat never blocks, whatever the path names.
bool Stat(const std::string& path, struct stat& st) { return stat(path.c_str(), &st) == 0; }

}  // namespace

void RequireRegularFile(const std::string& path) {
    struct stat st {};
    if (!Stat(path, st) || S_ISREG(st.st_mode)) return;
    throw LoadError(path + ": not a regular file (" + KindOf(st.st_mode) + ")");
}

void RequireDatasetPath(const std::string& path) {
    if (std::string_view(path).starts_with("/vsi")) return;
    struct stat st {};
    if (!Stat(path, st) || S_ISREG(st.st_mode) || S_ISDIR(st.st_mode)) return;
    throw LoadError(path + ": not a regular file or a folder (" + KindOf(st.st_mode) + ")");
}

}  // namespace terrain::detail
