#include "terrain/obj_reader.h"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <string_view>
#include <vector>

#include "input_file.h"
#include "terrain/load_error.h"
#include "text_numbers.h"

namespace terrain {
namespace {

class ObjParser {
  public:
    explicit ObjParser(const std::string& path) : path_(path) { out_.source = path; }

    // One logical line (continuations joined) that started on physical line `line`.
    void Statement(std::string_view text, uint64_t line);
    TinTerrain Finish();

  private:
    [[nodiscard]] std::string Where() const { return path_ + ":" + std::to_string(line_) + ": "; }
    void Vertex(std::string_view rest);
    void Face(std::string_view rest);

    // A positive index beyond the vertices read so far: allowed if the file defines it later.
    struct ForwardReference {
        uint64_t index;  // 0-based
        uint64_t line;
    };

    const std::string& path_;
    uint64_t line_ = 0;
    TinTerrain out_;
    std::vector<ForwardReference> forward_;
    std::vector<uint32_t> corners_;
};

void ObjParser::Statement(std::string_view text, uint64_t line) {
    line_ = line;
    const std::string_view keyword = detail::NextToken(text);
    if (keyword == "v") {
        Vertex(text);
    } else if (keyword == "f") {
        Face(text);
    } else if (keyword == "o" && out_.surface_name.empty()) {
        detail::SkipSpace(text);
        out_.surface_name = std::string(text);
    }
}

void ObjParser::Vertex(std::string_view rest) {
    Vec3 p;
    for (double* c : {&p.x, &p.y, &p.z}) {
        const std::string_view token = detail::NextToken(rest);
        if (token.empty()) throw LoadError(Where() + "'v' needs x y z");
        if (!detail::ParseDouble(token, *c) || !std::isfinite(*c))
            throw LoadError(Where() + "'" + std::string(token) + "' is not a finite number");
    }
    // Further numbers (w, or r g b colours) are ignored.
    if (out_.mesh.points.size() >= UINT32_MAX)
        throw LoadError(Where() + "more than 2^32 - 1 vertices");
    out_.mesh.points.push_back(p);
}

void ObjParser::Face(std::string_view rest) {
    corners_.clear();
    const auto count = static_cast<int64_t>(out_.mesh.points.size());
    for (std::string_view token = detail::NextToken(rest); !token.empty();
         token = detail::NextToken(rest)) {
        int64_t index = 0;
        if (!detail::ParseInt64(token.substr(0, token.find('/')), index))
            throw LoadError(Where() + "'" + std::string(token) + "' is not a vertex index");
        int64_t zero_based = 0;
        if (index > 0) {
            zero_based = index - 1;
            if (zero_based >= int64_t{UINT32_MAX})
                throw LoadError(Where() + "vertex index " + std::to_string(index) +
                                " is out of range");
            if (zero_based >= count) forward_.push_back({static_cast<uint64_t>(zero_based), line_});
        } else if (index < 0) {
            zero_based = count + index;
            if (zero_based < 0)
                throw LoadError(Where() + "relative vertex index " + std::to_string(index) +
                                " goes before the first vertex (" + std::to_string(count) +
                                " read so far)");
        } else {
            throw LoadError(Where() + "vertex index 0 (OBJ indices start at 1)");
        }
        corners_.push_back(static_cast<uint32_t>(zero_based));
    }
    if (corners_.size() < 3)
        throw LoadError(Where() + "a face needs 3 corners, this one has " +
                        std::to_string(corners_.size()));
    for (size_t k = 1; k + 1 < corners_.size(); ++k)
        out_.mesh.triangles.push_back({corners_[0], corners_[k], corners_[k + 1]});
}

TinTerrain ObjParser::Finish() {
    const size_t count = out_.mesh.points.size();
    for (const ForwardReference& f : forward_)
        if (f.index >= count)
            throw LoadError(path_ + ":" + std::to_string(f.line) + ": vertex index " +
                            std::to_string(f.index + 1) + " is out of range (the file has " +
                            std::to_string(count) + " vertices)");
    if (out_.mesh.triangles.empty()) throw LoadError(path_ + ": no faces in the file");
    return std::move(out_);
}

}  // namespace

TinTerrain ReadObj(const std::string& path) {
    detail::RequireRegularFile(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw LoadError(path + ": cannot open the file");
    ObjParser parser(path);
    std::string line, statement;
    uint64_t line_number = 0, statement_line = 0;
    while (std::getline(in, line)) {
        ++line_number;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (statement.empty()) statement_line = line_number;
        const bool continues = !line.empty() && line.back() == '\\';
        if (continues) line.back() = ' ';
        if (continues || !statement.empty()) {
            statement += line;
            if (continues) continue;
            parser.Statement(statement, statement_line);
            statement.clear();
        } else {
            parser.Statement(line, statement_line);
        }
    }
    if (in.bad()) throw LoadError(path + ": read error");
    if (!statement.empty()) parser.Statement(statement, statement_line);
    return parser.Finish();
}

}  // namespace terrain
