// Small helpers shared by the readers' tests.
#pragma once

#include <gdal_priv.h>
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <string>

#include "terrain/load_error.h"

namespace terrain {

// Writes `text` to a file named `name` in the test's temporary folder; returns its path.
inline std::string WriteTemp(const std::string& name, const std::string& text) {
    const std::string path = ::testing::TempDir() + name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

// Runs `f` and returns the LoadError's message; a test failure if it does not throw one.
inline std::string LoadErrorOf(const std::function<void()>& f) {
    try {
        f();
    } catch (const LoadError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no LoadError";
    return "";
}

// Writes `text` to `name`, reads it with `read` and returns the LoadError's message after the
// path it must start with; a test failure if there is none.
inline std::string ErrorAfterPath(const std::string& name, const std::string& text,
                                  const std::function<void(const std::string&)>& read) {
    const std::string path = WriteTemp(name, text);
    try {
        read(path);
    } catch (const LoadError& e) {
        const std::string message = e.what();
        EXPECT_EQ(message.rfind(path, 0), 0u) << message;  // names the file first
        return message.substr(path.size());
    }
    ADD_FAILURE() << "no LoadError for " << name;
    return "";
}

inline bool Contains(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

inline void RegisterGdal() {
    static const bool once = [] {
        GDALAllRegister();
        return true;
    }();
    (void)once;
}

}  // namespace terrain
