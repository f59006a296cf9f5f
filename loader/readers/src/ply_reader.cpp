#include "terrain/ply_reader.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string_view>
#include <utility>
#include <vector>

#include "input_file.h"
#include "terrain/load_error.h"
#include "text_numbers.h"

namespace terrain {
namespace {

enum class Scalar : uint8_t { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64 };

bool ParseScalar(std::string_view name, Scalar& type) {
    struct Name {
        std::string_view name;
        Scalar type;
    };
    static constexpr Name kNames[] = {
        {"char", Scalar::kInt8},       {"int8", Scalar::kInt8},       {"uchar", Scalar::kUInt8},
        {"uint8", Scalar::kUInt8},     {"short", Scalar::kInt16},     {"int16", Scalar::kInt16},
        {"ushort", Scalar::kUInt16},   {"uint16", Scalar::kUInt16},   {"int", Scalar::kInt32},
        {"int32", Scalar::kInt32},     {"uint", Scalar::kUInt32},     {"uint32", Scalar::kUInt32},
        {"float", Scalar::kFloat32},   {"float32", Scalar::kFloat32}, {"double", Scalar::kFloat64},
        {"float64", Scalar::kFloat64},
    };
    for (const Name& n : kNames)
        if (n.name == name) {
            type = n.type;
            return true;
        }
    return false;
}

size_t SizeOf(Scalar type) {
    switch (type) {
        case Scalar::kInt8:
        case Scalar::kUInt8:
            return 1;
        case Scalar::kInt16:
        case Scalar::kUInt16:
            return 2;
        case Scalar::kInt32:
        case Scalar::kUInt32:
        case Scalar::kFloat32:
            return 4;
        case Scalar::kFloat64:
            return 8;
    }
    return 1;
}

bool IsInteger(Scalar type) { return type != Scalar::kFloat32 && type != Scalar::kFloat64; }

template <typename T>
T Load(const unsigned char* bytes) {
    T value;
    std::memcpy(&value, bytes, sizeof value);
    return value;
}

double AsDouble(Scalar type, const unsigned char* bytes) {
    switch (type) {
        case Scalar::kInt8:
            return static_cast<double>(Load<int8_t>(bytes));
        case Scalar::kUInt8:
            return static_cast<double>(Load<uint8_t>(bytes));
        case Scalar::kInt16:
            return static_cast<double>(Load<int16_t>(bytes));
        case Scalar::kUInt16:
            return static_cast<double>(Load<uint16_t>(bytes));
        case Scalar::kInt32:
            return static_cast<double>(Load<int32_t>(bytes));
        case Scalar::kUInt32:
            return static_cast<double>(Load<uint32_t>(bytes));
        case Scalar::kFloat32:
            return static_cast<double>(Load<float>(bytes));
        case Scalar::kFloat64:
            return Load<double>(bytes);
    }
    return 0;
}

// For the integer types only (the header check makes sure).
int64_t AsInteger(Scalar type, const unsigned char* bytes) {
    switch (type) {
        case Scalar::kInt8:
            return Load<int8_t>(bytes);
        case Scalar::kUInt8:
            return Load<uint8_t>(bytes);
        case Scalar::kInt16:
            return Load<int16_t>(bytes);
        case Scalar::kUInt16:
            return Load<uint16_t>(bytes);
        case Scalar::kInt32:
            return Load<int32_t>(bytes);
        case Scalar::kUInt32:
            return Load<uint32_t>(bytes);
        case Scalar::kFloat32:
        case Scalar::kFloat64:
            break;
    }
    return 0;
}

enum class Format : uint8_t { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

enum class Role : uint8_t { kSkip, kX, kY, kZ, kIndices };

struct Property {
    std::string name;
    Scalar type = Scalar::kUInt8;        // a list's item type
    Scalar count_type = Scalar::kUInt8;  // lists only
    bool list = false;
    Role role = Role::kSkip;
    uint64_t line = 0;  // in the header
};

struct Element {
    std::string name;
    uint64_t count = 0;
    uint64_t line = 0;  // in the header
    std::vector<Property> properties;
};

// The binary data after the header, read in chunks; `remaining` bytes of it are left.
class BinaryInput {
  public:
    BinaryInput(std::istream& in, uint64_t size)
        : in_(in),
          buffer_(static_cast<size_t>(std::clamp<uint64_t>(size, 1, uint64_t{1} << 20))),
          remaining_(size) {}

    [[nodiscard]] uint64_t remaining() const { return remaining_; }

    // False when the file ends first.
    bool Read(unsigned char* out, size_t n) {
        if (n > remaining_) return false;
        while (n > 0) {
            if (pos_ == end_ && !Fill()) return false;
            const size_t take = std::min(n, end_ - pos_);
            std::memcpy(out, buffer_.data() + pos_, take);
            pos_ += take;
            out += take;
            n -= take;
            remaining_ -= take;
        }
        return true;
    }

    bool Skip(uint64_t n) {
        if (n > remaining_) return false;
        while (n > 0) {
            if (pos_ == end_ && !Fill()) return false;
            const size_t take = static_cast<size_t>(std::min<uint64_t>(n, end_ - pos_));
            pos_ += take;
            n -= take;
            remaining_ -= take;
        }
        return true;
    }

  private:
    bool Fill() {
        in_.read(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
        pos_ = 0;
        end_ = static_cast<size_t>(in_.gcount());
        return end_ > 0;
    }

    std::istream& in_;
    std::vector<char> buffer_;
    size_t pos_ = 0, end_ = 0;
    uint64_t remaining_;
};

constexpr size_t kMaxHeaderLine = 65536;

enum class HeaderRead : uint8_t { kLine, kEnd, kTooLong };

// One header line without its "\n" (and "\r"), at most kMaxHeaderLine bytes.
HeaderRead ReadHeaderLine(std::istream& in, std::string& line) {
    line.clear();
    using Traits = std::istream::traits_type;
    for (Traits::int_type c = in.get(); !Traits::eq_int_type(c, Traits::eof()); c = in.get()) {
        if (Traits::to_char_type(c) == '\n') {
            if (!line.empty() && line.back() == '\r') line.pop_back();
            return HeaderRead::kLine;
        }
        if (line.size() >= kMaxHeaderLine) return HeaderRead::kTooLong;
        line.push_back(Traits::to_char_type(c));
    }
    return line.empty() ? HeaderRead::kEnd : HeaderRead::kLine;
}

class PlyReader {
  public:
    explicit PlyReader(const std::string& path) : path_(path) { out_.source = path; }
    TinTerrain Read();

  private:
    [[nodiscard]] std::string At(uint64_t line) const {
        return path_ + ":" + std::to_string(line) + ": ";
    }
    // The element being read, for messages: "site.ply:12: face 3: " or "site.ply: face 3: ".
    [[nodiscard]] std::string Where(const Element& e, uint64_t k) const {
        return (format_ == Format::kAscii ? At(line_) : path_ + ": ") + e.name + " " +
               std::to_string(k) + ": ";
    }
    [[nodiscard]] std::string EndsEarly(const Element& e, uint64_t k) const {
        return Where(e, k) + "the file ends early (the header declares " + std::to_string(e.count) +
               " '" + e.name + "' elements)";
    }

    void Header();
    void HeaderStatement(std::string_view text);
    void CheckHeader(uint64_t data_bytes);
    void Ascii();
    void AsciiElement(const Element& e, uint64_t k, std::string_view rest);
    void Binary(uint64_t data_bytes);
    void Finish(const Element& e, uint64_t k, const Vec3& p);

    const std::string& path_;
    std::ifstream in_;
    uint64_t line_ = 0;
    bool have_format_ = false;
    Format format_ = Format::kAscii;
    std::vector<Element> elements_;
    const Element* vertex_ = nullptr;
    const Element* face_ = nullptr;
    std::vector<int64_t> corners_;
    TinTerrain out_;
};

void PlyReader::Header() {
    std::string line;
    if (ReadHeaderLine(in_, line) != HeaderRead::kLine) line.clear();
    std::string_view first = line;
    if (detail::NextToken(first) != "ply" || !detail::NextToken(first).empty())
        throw LoadError(path_ + ": not a PLY file (the first line is not 'ply')");
    line_ = 1;
    for (;;) {
        const HeaderRead read = ReadHeaderLine(in_, line);
        if (read == HeaderRead::kEnd)
            throw LoadError(path_ + ": the header ends without 'end_header' (after line " +
                            std::to_string(line_) + ")");
        ++line_;
        if (read == HeaderRead::kTooLong)
            throw LoadError(At(line_) + "a header line longer than " +
                            std::to_string(kMaxHeaderLine) + " bytes");
        std::string_view text = line;
        if (detail::NextToken(text) == "end_header") break;
        HeaderStatement(line);
    }
    if (in_.bad()) throw LoadError(path_ + ": read error");
    if (!have_format_) throw LoadError(path_ + ": the header has no 'format' line");
}

void PlyReader::HeaderStatement(std::string_view text) {
    const std::string_view keyword = detail::NextToken(text);
    if (keyword.empty() || keyword == "comment" || keyword == "obj_info") return;
    if (keyword == "format") {
        if (have_format_) throw LoadError(At(line_) + "a second 'format' line");
        const std::string_view name = detail::NextToken(text);
        const std::string_view version = detail::NextToken(text);
        if (name == "ascii") {
            format_ = Format::kAscii;
        } else if (name == "binary_little_endian") {
            format_ = Format::kBinaryLittleEndian;
        } else if (name == "binary_big_endian") {
            format_ = Format::kBinaryBigEndian;
        } else {
            throw LoadError(At(line_) + "unknown format '" + std::string(name) +
                            "' (PLY has ascii, binary_little_endian and binary_big_endian)");
        }
        double number = 0;
        if (!detail::ParseDouble(version, number) || number != 1.0)
            throw LoadError(At(line_) + "format version '" + std::string(version) +
                            "' (only 1.0 is known)");
        have_format_ = true;
    } else if (keyword == "element") {
        const std::string_view name = detail::NextToken(text);
        const std::string_view count = detail::NextToken(text);
        if (count.empty()) throw LoadError(At(line_) + "'element' needs a name and a count");
        Element e;
        if (!detail::ParseUInt64(count, e.count))
            throw LoadError(At(line_) + "'" + std::string(count) + "' is not an element count");
        e.name = std::string(name);
        e.line = line_;
        elements_.push_back(std::move(e));
    } else if (keyword == "property") {
        if (elements_.empty()) throw LoadError(At(line_) + "'property' before any 'element'");
        Element& e = elements_.back();
        Property p;
        p.line = line_;
        std::string_view type = detail::NextToken(text);
        if (type == "list") {
            p.list = true;
            const std::string_view count_type = detail::NextToken(text);
            if (!count_type.empty() && !ParseScalar(count_type, p.count_type))
                throw LoadError(At(line_) + "unknown property type '" + std::string(count_type) +
                                "'");
            type = detail::NextToken(text);
        }
        const std::string_view name = detail::NextToken(text);
        if (name.empty())
            throw LoadError(At(line_) + (p.list ? "'property list' needs a count type, an item "
                                                  "type and a name"
                                                : "'property' needs a type and a name"));
        if (!ParseScalar(type, p.type))
            throw LoadError(At(line_) + "unknown property type '" + std::string(type) + "'");
        for (const Property& q : e.properties)
            if (q.name == name)
                throw LoadError(At(line_) + "element '" + e.name + "' has two properties '" +
                                std::string(name) + "'");
        p.name = std::string(name);
        e.properties.push_back(std::move(p));
    } else {
        throw LoadError(At(line_) + "'" + std::string(keyword) + "' is not a PLY header keyword");
    }
}

void PlyReader::CheckHeader(uint64_t data_bytes) {
    for (Element& e : elements_) {
        if (e.name == "vertex") {
            if (vertex_ != nullptr) throw LoadError(At(e.line) + "a second 'vertex' element");
            vertex_ = &e;
            if (e.count > UINT32_MAX)
                throw LoadError(At(e.line) + "element 'vertex' declares " +
                                std::to_string(e.count) + " entries, more than 2^32 - 1");
            for (const auto& [name, role] :
                 {std::pair{"x", Role::kX}, std::pair{"y", Role::kY}, std::pair{"z", Role::kZ}}) {
                const auto it =
                    std::find_if(e.properties.begin(), e.properties.end(),
                                 [wanted = name](const Property& p) { return p.name == wanted; });
                if (it == e.properties.end())
                    throw LoadError(At(e.line) + "element 'vertex' has no property '" + name + "'");
                if (it->list) throw LoadError(At(it->line) + "'" + name + "' is a list");
                it->role = role;
            }
        } else if (e.name == "face") {
            if (face_ != nullptr) throw LoadError(At(e.line) + "a second 'face' element");
            face_ = &e;
            auto it = std::find_if(e.properties.begin(), e.properties.end(),
                                   [](const Property& p) { return p.name == "vertex_indices"; });
            if (it == e.properties.end())
                it = std::find_if(e.properties.begin(), e.properties.end(),
                                  [](const Property& p) { return p.name == "vertex_index"; });
            if (it == e.properties.end())
                throw LoadError(At(e.line) +
                                "element 'face' has no list property 'vertex_indices' (or "
                                "'vertex_index')");
            if (!it->list) throw LoadError(At(it->line) + "'" + it->name + "' is not a list");
            if (!IsInteger(it->count_type) || !IsInteger(it->type))
                throw LoadError(At(it->line) + "'" + it->name +
                                "' needs integer count and index types");
            it->role = Role::kIndices;
        }
        for (const Property& p : e.properties)
            if (p.list && !IsInteger(p.count_type))
                throw LoadError(At(p.line) + "list '" + p.name + "' has a non-integer count type");
    }
    if (vertex_ == nullptr) throw LoadError(path_ + ": no 'vertex' element in the header");
    if (face_ == nullptr)
        throw LoadError(path_ + ": no 'face' element in the header (a point cloud, not a mesh)");

    // Every count against what the data could hold at the least, before anything is allocated:
    // in binary, each scalar's size and each list's count; in ascii a character and a separator
    // per value (the last line may lack its newline).
    uint64_t budget = data_bytes + (format_ == Format::kAscii ? 1 : 0);
    for (const Element& e : elements_) {
        uint64_t least = 0;
        for (const Property& p : e.properties)
            least += format_ == Format::kAscii ? 2 : SizeOf(p.list ? p.count_type : p.type);
        if (least == 0) continue;  // nothing to read, however many
        if (e.count > budget / least)
            throw LoadError(At(e.line) + "element '" + e.name + "' declares " +
                            std::to_string(e.count) + " entries, more than the file can hold (" +
                            std::to_string(data_bytes) + " bytes of data, room for at most " +
                            std::to_string(budget / least) + ")");
        budget -= e.count * least;
    }
    out_.mesh.points.reserve(static_cast<size_t>(vertex_->count));
    out_.mesh.triangles.reserve(static_cast<size_t>(face_->count));
}

void PlyReader::Finish(const Element& e, uint64_t k, const Vec3& p) {
    if (&e == vertex_) {
        out_.mesh.points.push_back(p);
    } else if (&e == face_) {
        if (corners_.size() < 3)
            throw LoadError(Where(e, k) + "a face needs 3 vertices, this one has " +
                            std::to_string(corners_.size()));
        const uint64_t count = vertex_->count;
        for (const int64_t c : corners_)
            if (c < 0 || static_cast<uint64_t>(c) >= count)
                throw LoadError(Where(e, k) + "vertex index " + std::to_string(c) +
                                " is out of range (the file has " + std::to_string(count) +
                                " vertices)");
        const auto corner = [&](size_t i) { return static_cast<uint32_t>(corners_[i]); };
        for (size_t i = 1; i + 1 < corners_.size(); ++i)
            out_.mesh.triangles.push_back({corner(0), corner(i), corner(i + 1)});
    }
}

void PlyReader::Ascii() {
    std::string text;
    for (const Element& e : elements_) {
        if (e.properties.empty()) continue;
        for (uint64_t k = 0; k < e.count; ++k) {
            std::string_view rest;
            do {
                if (!std::getline(in_, text)) {
                    if (in_.bad()) throw LoadError(path_ + ": read error");
                    throw LoadError(EndsEarly(e, k));
                }
                ++line_;
                rest = text;
                detail::SkipSpace(rest);
            } while (rest.empty());
            AsciiElement(e, k, rest);
        }
    }
}

void PlyReader::AsciiElement(const Element& e, uint64_t k, std::string_view rest) {
    Vec3 p;
    corners_.clear();
    for (const Property& prop : e.properties) {
        std::string_view token = detail::NextToken(rest);
        if (token.empty())
            throw LoadError(Where(e, k) + "the line ends before property '" + prop.name + "'");
        if (!prop.list) {
            double* c = prop.role == Role::kX   ? &p.x
                        : prop.role == Role::kY ? &p.y
                        : prop.role == Role::kZ ? &p.z
                                                : nullptr;
            if (c == nullptr) continue;
            if (!detail::ParseDouble(token, *c))
                throw LoadError(Where(e, k) + "'" + std::string(token) + "' is not a number ('" +
                                prop.name + "')");
            if (!std::isfinite(*c))
                throw LoadError(Where(e, k) + "'" + std::string(token) +
                                "' is not a finite number ('" + prop.name + "')");
            continue;
        }
        int64_t count = 0;
        if (!detail::ParseInt64(token, count) || count < 0)
            throw LoadError(Where(e, k) + "'" + std::string(token) + "' is not a count for list '" +
                            prop.name + "'");
        for (int64_t i = 0; i < count; ++i) {
            token = detail::NextToken(rest);
            if (token.empty())
                throw LoadError(Where(e, k) + "the line ends inside list '" + prop.name +
                                "' (it has " + std::to_string(i) + " of its " +
                                std::to_string(count) + " values)");
            if (prop.role != Role::kIndices) continue;
            int64_t index = 0;
            if (!detail::ParseInt64(token, index))
                throw LoadError(Where(e, k) + "'" + std::string(token) + "' is not a vertex index");
            corners_.push_back(index);
        }
    }
    const std::string_view extra = detail::NextToken(rest);
    if (!extra.empty())
        throw LoadError(Where(e, k) + "more values than the header declares (the first extra is '" +
                        std::string(extra) + "')");
    Finish(e, k, p);
}

void PlyReader::Binary(uint64_t data_bytes) {
    BinaryInput input(in_, data_bytes);
    const bool swap =
        (format_ == Format::kBinaryBigEndian) != (std::endian::native == std::endian::big);
    unsigned char bytes[8];
    const auto read = [&](Scalar type) {
        const size_t size = SizeOf(type);
        if (!input.Read(bytes, size)) return false;
        if (swap) std::reverse(bytes, bytes + size);
        return true;
    };
    for (const Element& e : elements_) {
        if (e.properties.empty()) continue;
        for (uint64_t k = 0; k < e.count; ++k) {
            Vec3 p;
            corners_.clear();
            for (const Property& prop : e.properties) {
                if (!prop.list) {
                    if (prop.role == Role::kSkip) {
                        if (!input.Skip(SizeOf(prop.type))) throw LoadError(EndsEarly(e, k));
                        continue;
                    }
                    if (!read(prop.type)) throw LoadError(EndsEarly(e, k));
                    double& c = prop.role == Role::kX ? p.x : prop.role == Role::kY ? p.y : p.z;
                    c = AsDouble(prop.type, bytes);
                    if (!std::isfinite(c))
                        throw LoadError(Where(e, k) + "'" + prop.name + "' is not a finite number");
                    continue;
                }
                if (!read(prop.count_type)) throw LoadError(EndsEarly(e, k));
                const int64_t count = AsInteger(prop.count_type, bytes);
                if (count < 0)
                    throw LoadError(Where(e, k) + "list '" + prop.name + "' has count " +
                                    std::to_string(count));
                // count < 2^32 and an item is at most 8 bytes: no overflow.
                const uint64_t size = static_cast<uint64_t>(count) * SizeOf(prop.type);
                if (size > input.remaining()) throw LoadError(EndsEarly(e, k));
                if (prop.role != Role::kIndices) {
                    if (!input.Skip(size)) throw LoadError(EndsEarly(e, k));
                    continue;
                }
                for (int64_t i = 0; i < count; ++i) {
                    if (!read(prop.type)) throw LoadError(EndsEarly(e, k));
                    corners_.push_back(AsInteger(prop.type, bytes));
                }
            }
            Finish(e, k, p);
        }
    }
    if (in_.bad()) throw LoadError(path_ + ": read error");
}

TinTerrain PlyReader::Read() {
    detail::RequireRegularFile(path_);
    in_.open(path_, std::ios::binary);
    if (!in_) throw LoadError(path_ + ": cannot open the file");
    in_.seekg(0, std::ios::end);
    const std::streamoff size = in_.tellg();
    in_.seekg(0, std::ios::beg);
    if (size < 0 || !in_) throw LoadError(path_ + ": cannot tell the file's size");
    Header();
    if (in_.eof()) in_.clear();  // "end_header" was the last line, without a newline
    const std::streamoff start = in_.tellg();
    if (start < 0 || start > size) throw LoadError(path_ + ": read error");
    const auto data_bytes = static_cast<uint64_t>(size - start);
    CheckHeader(data_bytes);
    if (format_ == Format::kAscii)
        Ascii();
    else
        Binary(data_bytes);
    if (out_.mesh.triangles.empty()) throw LoadError(path_ + ": no faces in the file");
    return std::move(out_);
}

}  // namespace

TinTerrain ReadPly(const std::string& path) { return PlyReader(path).Read(); }

}  // namespace terrain
