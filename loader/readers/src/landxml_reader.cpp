#include "terrain/landxml_reader.h"

#include <expat.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "gdal_support.h"
#include "input_file.h"
#include "terrain/load_error.h"
#include "text_numbers.h"

namespace terrain {
namespace {

// Element names without a namespace prefix ("lx:Surface" -> "Surface"): the parser runs
// without namespace processing, and writers use default namespaces or prefixes alike.
std::string_view LocalName(const XML_Char* name) {
    const std::string_view n(name);
    const size_t colon = n.rfind(':');
    return colon == std::string_view::npos ? n : n.substr(colon + 1);
}

const char* Attribute(const XML_Char** attributes, std::string_view key) {
    for (int i = 0; attributes[i] != nullptr; i += 2)
        if (LocalName(attributes[i]) == key) return attributes[i + 1];
    return nullptr;
}

struct RawTriangle {
    std::array<uint64_t, 3> ids;
    uint64_t line;  // of its <F>, for errors found after parsing
};

// The expat callbacks. They must not throw through expat's C frames: a fault is recorded and
// the parser stopped, and ReadLandXml throws it once XML_Parse returns.
class LandXmlParser {
  public:
    LandXmlParser(const std::string& path, const std::string& wanted, XML_Parser parser)
        : path_(path), wanted_(wanted), parser_(parser) {}

    static void XMLCALL OnStart(void* self, const XML_Char* name, const XML_Char** attributes) {
        static_cast<LandXmlParser*>(self)->Start(LocalName(name), attributes);
    }
    static void XMLCALL OnEnd(void* self, const XML_Char* name) {
        static_cast<LandXmlParser*>(self)->End(LocalName(name));
    }
    static void XMLCALL OnText(void* self, const XML_Char* text, int length) {
        auto* p = static_cast<LandXmlParser*>(self);
        if (p->text_element_ != TextElement::kNone)
            p->text_.append(text, static_cast<size_t>(length));
    }

    [[nodiscard]] const std::optional<std::string>& fault() const { return fault_; }

    // After parsing: the surface, resolved; throws LoadError.
    TinTerrain Finish();

  private:
    enum class Section : uint8_t { kNone, kPnts, kFaces };
    enum class TextElement : uint8_t { kNone, kPoint, kFace };

    void Start(std::string_view name, const XML_Char** attributes);
    void End(std::string_view name);
    void EndPoint();
    void EndFace();
    void Fail(const std::string& fault) {
        if (!fault_)
            fault_ = path_ + ":" + std::to_string(XML_GetCurrentLineNumber(parser_)) + ": " + fault;
        XML_StopParser(parser_, XML_FALSE);
    }

    const std::string& path_;
    const std::string& wanted_;
    XML_Parser parser_;
    std::optional<std::string> fault_;

    bool seen_crs_ = false;
    int epsg_ = 0;
    std::string ogc_wkt_, crs_name_, linear_unit_, elevation_unit_;

    std::vector<std::string> surface_names_;  // every <Surface> seen, for the not-found error
    bool in_surface_ = false;
    std::string surface_name_;
    bool found_ = false;       // the wanted surface's TIN definition has started
    bool collecting_ = false;  // inside that definition
    Section section_ = Section::kNone;
    TextElement text_element_ = TextElement::kNone;
    std::string text_;
    bool point_has_id_ = false;
    std::string point_id_;
    bool face_invisible_ = false;

    TinTerrain result_;
    std::unordered_map<uint64_t, uint32_t> index_of_id_;
    std::vector<RawTriangle> raw_;
    std::vector<uint64_t> face_ids_;
};

void LandXmlParser::Start(std::string_view name, const XML_Char** attributes) {
    if (collecting_) {
        if (name == "Pnts") {
            section_ = Section::kPnts;
        } else if (name == "Faces") {
            section_ = Section::kFaces;
        } else if (name == "P" && section_ == Section::kPnts) {
            text_element_ = TextElement::kPoint;
            text_.clear();
            const char* id = Attribute(attributes, "id");
            point_has_id_ = id != nullptr;
            point_id_ = point_has_id_ ? id : "";
        } else if (name == "F" && section_ == Section::kFaces) {
            text_element_ = TextElement::kFace;
            text_.clear();
            const char* i = Attribute(attributes, "i");
            face_invisible_ = i != nullptr && std::string_view(i) == "1";
        }
        return;
    }
    if (name == "Surface") {
        in_surface_ = true;
        const char* n = Attribute(attributes, "name");
        surface_name_ = n != nullptr ? n : "";
        surface_names_.push_back(surface_name_);
    } else if (name == "Definition" && in_surface_ && !found_) {
        const char* type = Attribute(attributes, "surfType");
        // surfType is required by the schema; a Definition without it is read as a TIN.
        const bool tin = type == nullptr || std::string_view(type) == "TIN";
        if (wanted_.empty() ? tin : surface_name_ == wanted_) {
            if (!tin)
                return Fail("surface '" + surface_name_ + "' is a " + type + " surface, not a TIN");
            found_ = collecting_ = true;
            result_.surface_name = surface_name_;
        }
    } else if (name == "CoordinateSystem" && !seen_crs_) {
        seen_crs_ = true;
        if (const char* code = Attribute(attributes, "epsgCode")) {
            uint64_t value = 0;
            if (!detail::ParseUInt64(code, value) || value == 0 || value > 999999)
                return Fail("<CoordinateSystem>: epsgCode '" + std::string(code) +
                            "' is not an EPSG code");
            epsg_ = static_cast<int>(value);
        }
        if (const char* wkt = Attribute(attributes, "ogcWktCode")) ogc_wkt_ = wkt;
        for (const char* key : {"name", "desc", "horizontalCoordinateSystemName"})
            if (const char* v = Attribute(attributes, key); v != nullptr && crs_name_.empty())
                crs_name_ = v;
    } else if (name == "Metric" || name == "Imperial") {
        if (const char* v = Attribute(attributes, "linearUnit")) linear_unit_ = v;
        if (const char* v = Attribute(attributes, "elevationUnit")) elevation_unit_ = v;
    }
}

void LandXmlParser::End(std::string_view name) {
    if (collecting_) {
        if (text_element_ == TextElement::kPoint && name == "P") {
            text_element_ = TextElement::kNone;
            EndPoint();
        } else if (text_element_ == TextElement::kFace && name == "F") {
            text_element_ = TextElement::kNone;
            EndFace();
        } else if (name == "Pnts" || name == "Faces") {
            section_ = Section::kNone;
        } else if (name == "Definition") {
            collecting_ = false;
        }
        return;
    }
    if (name == "Surface") in_surface_ = false;
}

void LandXmlParser::EndPoint() {
    std::string_view rest(text_);
    double v[3];
    for (double& value : v) {
        const std::string_view token = detail::NextToken(rest);
        if (token.empty())
            return Fail("<P id=\"" + point_id_ + "\">: needs 3 numbers (northing easting height)");
        if (!detail::ParseDouble(token, value) || !std::isfinite(value))
            return Fail("<P id=\"" + point_id_ + "\">: '" + std::string(token) +
                        "' is not a finite number");
    }
    if (!detail::NextToken(rest).empty())
        return Fail("<P id=\"" + point_id_ + "\">: more than 3 numbers");
    uint64_t id = 0;
    if (!point_has_id_)
        id = result_.mesh.points.size() + 1;
    else if (!detail::ParseUInt64(point_id_, id))
        return Fail("<P>: id '" + point_id_ + "' is not a non-negative integer");
    if (result_.mesh.points.size() >= UINT32_MAX) return Fail("<P>: more than 2^32 - 1 points");
    const auto index = static_cast<uint32_t>(result_.mesh.points.size());
    if (!index_of_id_.emplace(id, index).second)
        return Fail("<P>: duplicate point id " + std::to_string(id));
    result_.mesh.points.push_back({v[1], v[0], v[2]});  // written N E Z
}

void LandXmlParser::EndFace() {
    if (face_invisible_) {
        ++result_.invisible_faces;
        return;
    }
    face_ids_.clear();
    std::string_view rest(text_);
    for (std::string_view token = detail::NextToken(rest); !token.empty();
         token = detail::NextToken(rest)) {
        uint64_t id = 0;
        if (!detail::ParseUInt64(token, id))
            return Fail("<F>: '" + std::string(token) + "' is not a point id");
        face_ids_.push_back(id);
    }
    if (face_ids_.size() < 3)
        return Fail("<F>: a face needs 3 point ids, this one has " +
                    std::to_string(face_ids_.size()));
    const uint64_t line = XML_GetCurrentLineNumber(parser_);
    for (size_t k = 1; k + 1 < face_ids_.size(); ++k)
        raw_.push_back({{face_ids_[0], face_ids_[k], face_ids_[k + 1]}, line});
}

TinTerrain LandXmlParser::Finish() {
    if (!found_) {
        if (surface_names_.empty()) throw LoadError(path_ + ": no <Surface> in the file");
        std::string names;
        for (const std::string& n : surface_names_)
            names += (names.empty() ? "'" : ", '") + n + "'";
        if (!wanted_.empty() && std::find(surface_names_.begin(), surface_names_.end(), wanted_) !=
                                    surface_names_.end())
            throw LoadError(path_ + ": surface '" + wanted_ + "' has no <Definition>");
        if (!wanted_.empty())
            throw LoadError(path_ + ": no surface named '" + wanted_ + "' (surfaces: " + names +
                            ")");
        throw LoadError(path_ + ": no TIN surface (surfaces: " + names + ")");
    }
    result_.source = path_;
    auto& triangles = result_.mesh.triangles;
    triangles.reserve(raw_.size());
    for (const RawTriangle& t : raw_) {
        std::array<uint32_t, 3> tri;
        for (size_t k = 0; k < 3; ++k) {
            const auto it = index_of_id_.find(t.ids[k]);
            if (it == index_of_id_.end())
                throw LoadError(path_ + ":" + std::to_string(t.line) + ": <F>: point id " +
                                std::to_string(t.ids[k]) + " is not a <P> of surface '" +
                                result_.surface_name + "'");
            tri[k] = it->second;
        }
        triangles.push_back(tri);
    }
    if (triangles.empty())
        throw LoadError(path_ + ": surface '" + result_.surface_name + "' has no visible face");

    if (epsg_ != 0)
        result_.crs = detail::CrsFromEpsg(epsg_);
    else if (!ogc_wkt_.empty())
        result_.crs = detail::CrsFromWkt(ogc_wkt_);
    if (result_.crs.name.empty()) result_.crs.name = crs_name_;
    if (result_.crs.horizontal_unit.empty()) result_.crs.horizontal_unit = linear_unit_;
    result_.crs.vertical_unit = !elevation_unit_.empty() ? elevation_unit_ : linear_unit_;
    return std::move(result_);
}

struct ParserDeleter {
    void operator()(XML_ParserStruct* p) const { XML_ParserFree(p); }
};
struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
};

}  // namespace

TinTerrain ReadLandXml(const std::string& path, const std::string& surface) {
    detail::RequireRegularFile(path);
    std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
    if (!file) throw LoadError(path + ": cannot open the file (" + std::strerror(errno) + ")");
    std::unique_ptr<XML_ParserStruct, ParserDeleter> parser(XML_ParserCreate(nullptr));
    if (!parser) throw LoadError(path + ": cannot create an XML parser");
    LandXmlParser state(path, surface, parser.get());
    XML_SetUserData(parser.get(), &state);
    XML_SetElementHandler(parser.get(), &LandXmlParser::OnStart, &LandXmlParser::OnEnd);
    XML_SetCharacterDataHandler(parser.get(), &LandXmlParser::OnText);

    constexpr int kChunk = 1 << 16;
    for (;;) {
        void* buffer = XML_GetBuffer(parser.get(), kChunk);
        if (buffer == nullptr) throw LoadError(path + ": out of memory for the XML parser");
        const size_t n = std::fread(buffer, 1, kChunk, file.get());
        if (std::ferror(file.get())) throw LoadError(path + ": read error");
        const bool last = n < size_t{kChunk};
        if (XML_ParseBuffer(parser.get(), static_cast<int>(n), last) != XML_STATUS_OK) {
            if (state.fault()) throw LoadError(*state.fault());
            throw LoadError(path + ":" + std::to_string(XML_GetCurrentLineNumber(parser.get())) +
                            ": malformed XML: " + XML_ErrorString(XML_GetErrorCode(parser.get())));
        }
        if (last) break;
    }
    detail::EnsureGdalRegistered();
    detail::GdalErrorCapture errors;  // an EPSG code PROJ does not know is not a failure here
    return state.Finish();
}

}  // namespace terrain
