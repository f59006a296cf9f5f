#include "fuzz_support.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace terrain::fuzz {

const std::string& InputFolder() {
    static const std::string folder = [] {
        const std::filesystem::path base = std::filesystem::exists("/dev/shm")
                                               ? std::filesystem::path("/dev/shm")
                                               : std::filesystem::temp_directory_path();
        const std::filesystem::path dir = base / ("terrain-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(dir);
        return dir.string();
    }();
    return folder;
}

std::string WriteInput(const std::string& name, std::string_view bytes) {
    const std::string path = InputFolder() + "/" + name;
    std::ofstream file(path, std::ios::binary | std::ios::trunc);
    file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!file.flush()) Fault();
    return path;
}

}  // namespace terrain::fuzz
