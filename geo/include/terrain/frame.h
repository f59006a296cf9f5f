// Frames: what a request's plan positions are in, and the conversion between a frame and a
// terrain's source CRS (through PROJ).
//
// A frame is the source CRS itself (the default: no conversion), any CRS PROJ reads ("EPSG:4326",
// "EPSG:32618", a PROJ string, WKT), or a local east-north-up frame about an origin given in WGS 84
// longitude, latitude and height (a VR world's frame). Geographic CRSs always take x = longitude,
// y = latitude in degrees, whatever axis order their definition declares (as GIS software does).
//
// A local frame is flat, as VR and game engines assume: plan x (east) and y (north) are metres in
// the transverse Mercator projection about the origin with scale 1 on its meridian (the scale
// error is 1.2e-8 at 1 km east or west and 1.2e-6 at 10 km), and heights are the terrain's heights
// minus the origin's height (the earth's curvature, 7.8 m at 10 km, is not subtracted).
// Transverse Mercator rather than azimuthal equidistant: PROJ converts it in half the time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>

#include "terrain/ellipsoid.h"
#include "terrain/types.h"

namespace terrain::geo {

// A frame that cannot be made (PROJ cannot read it, no operation between it and the source, the
// terrain's CRS unknown): the message says which and why.
class FrameError : public std::invalid_argument {
  public:
    using std::invalid_argument::invalid_argument;
};

struct FrameSpec {
    enum class Kind { kSource, kCrs, kLocal };
    Kind kind = Kind::kSource;
    std::string crs;                                 // kCrs
    double longitude = 0, latitude = 0, height = 0;  // kLocal: the origin, WGS 84

    [[nodiscard]] static FrameSpec Source() { return {}; }
    [[nodiscard]] static FrameSpec Crs(std::string crs);
    [[nodiscard]] static FrameSpec Local(double longitude, double latitude, double height);
    [[nodiscard]] bool is_source() const { return kind == Kind::kSource; }
    // Names the frame uniquely (the cache's key) and readably (messages).
    [[nodiscard]] std::string Key() const;
    // Throws FrameError for an origin off the earth (latitude beyond +-90, not finite) or an
    // empty or oversized CRS text.
    void Validate() const;
};

// The longest CRS text a frame may give (WKT of a compound CRS is a few kilobytes).
inline constexpr size_t kMaxFrameCrsBytes = 16384;

// The source CRS of a terrain, as the conversions need it.
struct SourceCrs {
    uint64_t id = 0;  // names the terrain build (its pack id): part of the cache's key
    std::string wkt;  // empty: unknown, then only FrameSpec::Source() can be served
    bool geographic = false;
};

// Converts positions between one frame and one terrain's source CRS. Made and used on one
// thread (PROJ's objects are per thread): get it from TransformFor.
class FrameTransform {
  public:
    // Throws FrameError.
    FrameTransform(const SourceCrs& source, const FrameSpec& frame);
    ~FrameTransform();
    FrameTransform(const FrameTransform&) = delete;
    FrameTransform& operator=(const FrameTransform&) = delete;

    // Frame to source, in place. A point PROJ cannot convert becomes infinite (so the locator
    // answers INVALID_POSITION); NaN stays NaN.
    void ToSource(std::span<Vec2> points) const;
    // Source to frame, in place.
    void FromSource(std::span<Vec2> points) const;
    [[nodiscard]] Vec2 FromSource(Vec2 p) const;

    // What the frame's heights are relative to the terrain's: subtracted from every height.
    [[nodiscard]] double height_offset() const { return height_offset_; }
    // Whether the frame's plan units are degrees (then paths are geodesics, lengths metres).
    [[nodiscard]] bool geographic() const { return geographic_; }
    // The frame's ellipsoid, when it is geographic.
    [[nodiscard]] const Ellipsoid& ellipsoid() const { return ellipsoid_; }
    // Whether no conversion happens (the source frame, or a CRS equivalent to the source's).
    [[nodiscard]] bool identity() const { return operation_ == nullptr; }

  private:
    struct Operation;
    std::unique_ptr<Operation> operation_;
    double height_offset_ = 0;
    bool geographic_ = false;
    Ellipsoid ellipsoid_;
};

// This thread's transform from `frame` to `source`'s CRS, made on first use and kept among the
// thread's last kTransformsPerThread (making one reads PROJ's database: about a millisecond).
// Valid until the thread's next call. Throws FrameError.
[[nodiscard]] const FrameTransform& TransformFor(const SourceCrs& source, const FrameSpec& frame);
inline constexpr size_t kTransformsPerThread = 16;

}  // namespace terrain::geo
