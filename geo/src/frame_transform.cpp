#include <algorithm>
#include <cmath>
#include <cstdio>
#include <list>
#include <utility>

#include "proj_context.h"
#include "terrain/frame.h"
#include "terrain/text_safety.h"

namespace terrain::geo {

ProjContext::ProjContext() : context_(proj_context_create()) {
    proj_log_level(context_, PJ_LOG_NONE);  // errors come back as FrameError messages
}

ProjContext::~ProjContext() { proj_context_destroy(context_); }

std::string ProjContext::LastError() const {
    const char* text = proj_context_errno_string(context_, proj_context_errno(context_));
    return text != nullptr ? text : "unknown error";
}

ProjObject ProjContext::CreateCrs(const std::string& text) const {
    std::string definition = text;
    // A PROJ string is an operation unless it says it is a CRS.
    if (definition.starts_with('+') && definition.find("type=crs") == std::string::npos) {
        definition += " +type=crs";
    }
    ProjObject crs{proj_create(context_, definition.c_str())};
    if (!crs) {
        throw FrameError("PROJ cannot read the CRS '" + EscapeForMessage(text.substr(0, 200)) +
                         "': " + LastError());
    }
    if (proj_is_crs(crs.get()) == 0) {
        throw FrameError("'" + EscapeForMessage(text.substr(0, 200)) + "' is not a CRS");
    }
    return crs;
}

ProjContext& ThisThreadContext() {
    thread_local ProjContext context;
    return context;
}

namespace {

bool IsGeographic(const ProjContext& context, const PJ* crs) {
    const PJ_TYPE type = proj_get_type(crs);
    if (type == PJ_TYPE_GEOGRAPHIC_2D_CRS || type == PJ_TYPE_GEOGRAPHIC_3D_CRS ||
        type == PJ_TYPE_GEOGRAPHIC_CRS) {
        return true;
    }
    if (type == PJ_TYPE_COMPOUND_CRS) {
        ProjObject horizontal{proj_crs_get_sub_crs(context.get(), crs, 0)};
        return horizontal && IsGeographic(context, horizontal.get());
    }
    return false;
}

std::string LocalDefinition(const FrameSpec& frame) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "+proj=tmerc +lat_0=%.17g +lon_0=%.17g +k=1 +x_0=0 +y_0=0 +datum=WGS84 +units=m "
                  "+type=crs",
                  frame.latitude, frame.longitude);
    return text;
}

}  // namespace

struct FrameTransform::Operation {
    ProjObject pj;
};

FrameTransform::FrameTransform(const SourceCrs& source, const FrameSpec& frame) {
    frame.Validate();
    if (frame.is_source()) {
        geographic_ = source.geographic;
        if (geographic_ && !source.wkt.empty()) ellipsoid_ = EllipsoidOf(source.wkt);
        return;
    }
    if (source.wkt.empty()) {
        throw FrameError(
            "the terrain's CRS is unknown, so positions can be given in its own "
            "coordinates only (no frame)");
    }
    ProjContext& context = ThisThreadContext();
    ProjObject source_crs = context.CreateCrs(source.wkt);
    // Plan positions only: a compound CRS (a horizontal one plus heights on a geoid) converts by
    // its horizontal part, so no geoid grid is ever needed.
    if (proj_get_type(source_crs.get()) == PJ_TYPE_COMPOUND_CRS) {
        if (ProjObject horizontal{proj_crs_get_sub_crs(context.get(), source_crs.get(), 0)}) {
            source_crs = std::move(horizontal);
        }
    }
    const std::string definition =
        frame.kind == FrameSpec::Kind::kLocal ? LocalDefinition(frame) : frame.crs;
    const ProjObject frame_crs = context.CreateCrs(definition);
    geographic_ = IsGeographic(context, frame_crs.get());
    if (geographic_) ellipsoid_ = EllipsoidOf(definition);
    if (frame.kind == FrameSpec::Kind::kLocal) height_offset_ = frame.height;
    if (proj_is_equivalent_to(frame_crs.get(), source_crs.get(), PJ_COMP_EQUIVALENT) != 0) {
        return;  // identity
    }
    ProjObject raw{proj_create_crs_to_crs_from_pj(context.get(), frame_crs.get(), source_crs.get(),
                                                  nullptr, nullptr)};
    if (!raw) {
        throw FrameError("PROJ has no conversion from frame '" +
                         EscapeForMessage(frame.Key().substr(0, 200)) +
                         "' to the terrain's CRS: " + context.LastError());
    }
    // Longitude first, latitude second, on both sides (the proto's and the readers' order).
    ProjObject normalized{proj_normalize_for_visualization(context.get(), raw.get())};
    if (!normalized) {
        throw FrameError("PROJ cannot order the axes of frame '" +
                         EscapeForMessage(frame.Key().substr(0, 200)) +
                         "': " + context.LastError());
    }
    operation_ = std::make_unique<Operation>(Operation{std::move(normalized)});
}

FrameTransform::~FrameTransform() = default;

namespace {

void Transform(PJ* pj, PJ_DIRECTION direction, std::span<Vec2> points) {
    if (points.empty()) return;
    proj_trans_generic(pj, direction, &points[0].x, sizeof(Vec2), points.size(), &points[0].y,
                       sizeof(Vec2), points.size(), nullptr, 0, 0, nullptr, 0, 0);
    // PROJ marks a failed point with HUGE_VAL (infinite): INVALID_POSITION downstream.
    proj_errno_reset(pj);
}

}  // namespace

void FrameTransform::ToSource(std::span<Vec2> points) const {
    if (operation_) Transform(operation_->pj.get(), PJ_FWD, points);
}

void FrameTransform::FromSource(std::span<Vec2> points) const {
    if (operation_) Transform(operation_->pj.get(), PJ_INV, points);
}

Vec2 FrameTransform::FromSource(Vec2 p) const {
    FromSource(std::span<Vec2>(&p, 1));
    return p;
}

const FrameTransform& TransformFor(const SourceCrs& source, const FrameSpec& frame) {
    struct Entry {
        uint64_t source_id;
        std::string key;
        std::unique_ptr<FrameTransform> transform;
    };
    // The context first, so that it is made before and destroyed after the transforms in it.
    (void)ThisThreadContext();
    thread_local std::list<Entry> recent;  // most recently used first
    const std::string key = frame.Key();
    const auto hit = std::find_if(recent.begin(), recent.end(), [&](const Entry& e) {
        return e.source_id == source.id && e.key == key;
    });
    if (hit != recent.end()) {
        recent.splice(recent.begin(), recent, hit);
        return *recent.front().transform;
    }
    auto transform = std::make_unique<FrameTransform>(source, frame);  // throws before any change
    recent.push_front(Entry{source.id, key, std::move(transform)});
    if (recent.size() > kTransformsPerThread) recent.pop_back();
    return *recent.front().transform;
}

}  // namespace terrain::geo
