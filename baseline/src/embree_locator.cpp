#include "terrain/embree_locator.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace terrain {
namespace {

const char* ErrorName(RTCError code) {
    switch (code) {
        case RTC_ERROR_NONE:
            return "no error";
        case RTC_ERROR_UNKNOWN:
            return "unknown error";
        case RTC_ERROR_INVALID_ARGUMENT:
            return "invalid argument";
        case RTC_ERROR_INVALID_OPERATION:
            return "invalid operation";
        case RTC_ERROR_OUT_OF_MEMORY:
            return "out of memory";
        case RTC_ERROR_UNSUPPORTED_CPU:
            return "unsupported CPU";
        case RTC_ERROR_CANCELLED:
            return "cancelled";
    }
    return "unrecognised error";
}

struct GeometryDeleter {
    void operator()(RTCGeometryTy* geometry) const { rtcReleaseGeometry(geometry); }
};

}  // namespace

bool EmbreeLocator::OnMemory(void* state, ssize_t bytes, bool /*post*/) {
    // Allocations come as positive bytes, frees (and undone allocations) as negative ones, so
    // the running sum is what the device holds.
    auto& s = *static_cast<DeviceState*>(state);
    const int64_t now = s.current_bytes.fetch_add(bytes) + bytes;
    int64_t peak = s.peak_bytes.load();
    while (now > peak && !s.peak_bytes.compare_exchange_weak(peak, now)) {
    }
    return true;  // never refuse: the baseline is measured, not limited
}

void EmbreeLocator::OnError(void* state, RTCError code, const char* message) {
    auto& s = *static_cast<DeviceState*>(state);
    const std::lock_guard<std::mutex> lock(s.error_mutex);
    s.last_error = std::string(ErrorName(code)) + (message ? std::string(": ") + message : "");
}

void EmbreeLocator::Check(const char* step) const {
    const RTCError code = rtcGetDeviceError(device_.get());
    if (code == RTC_ERROR_NONE) return;
    std::string detail;
    {
        const std::lock_guard<std::mutex> lock(state_->error_mutex);
        detail = state_->last_error.empty() ? ErrorName(code) : state_->last_error;
    }
    throw std::runtime_error(std::string("embree locator: ") + step + " failed (" + detail + ")");
}

EmbreeLocator::EmbreeLocator(const Terrain& terrain)
    : Locator(terrain), state_(std::make_unique<DeviceState>()) {
    const TriangleMesh& mesh = terrain.mesh;
    if (mesh.triangle_count() == 0)
        throw std::runtime_error("embree locator: the mesh has no triangles");
    device_.reset(rtcNewDevice(nullptr));
    if (!device_) {
        throw std::runtime_error(std::string("embree locator: rtcNewDevice failed (") +
                                 ErrorName(rtcGetDeviceError(nullptr)) + ")");
    }
    rtcSetDeviceErrorFunction(device_.get(), &EmbreeLocator::OnError, state_.get());
    rtcSetDeviceMemoryMonitorFunction(device_.get(), &EmbreeLocator::OnMemory, state_.get());
    Check("configuring the device");

    scene_.reset(rtcNewScene(device_.get()));
    Check("rtcNewScene");
    // A static terrain is built once at start-up and then queried millions of times, so the
    // slower high-quality (SAH, spatial split) build pays for itself. ROBUST: our rays often
    // pass exactly through a shared edge or vertex (lattice points on edges are common), which
    // is the case robust traversal is for. Not COMPACT (we measure the memory instead) and not
    // DYNAMIC (nothing moves).
    rtcSetSceneFlags(scene_.get(), RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene_.get(), RTC_BUILD_QUALITY_HIGH);

    const std::unique_ptr<RTCGeometryTy, GeometryDeleter> geometry(
        rtcNewGeometry(device_.get(), RTC_GEOMETRY_TYPE_TRIANGLE));
    Check("rtcNewGeometry");
    rtcSetGeometryBuildQuality(geometry.get(), RTC_BUILD_QUALITY_HIGH);
    quantum_ = mesh.frame().quantum;
    auto* vertices = static_cast<float*>(
        rtcSetNewGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                3 * sizeof(float), mesh.vertex_count()));
    Check("allocating the vertex buffer");
    auto* indices = static_cast<uint32_t*>(
        rtcSetNewGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(uint32_t), mesh.triangle_count()));
    Check("allocating the index buffer");

    float top = -std::numeric_limits<float>::infinity();
    for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
        const MeshVertex& mv = mesh.vertex(v);
        vertices[3 * size_t{v}] = static_cast<float>(mv.xy.x * quantum_);
        vertices[3 * size_t{v} + 1] = static_cast<float>(mv.xy.y * quantum_);
        vertices[3 * size_t{v} + 2] = mv.z;
        top = std::max(top, mv.z);
    }
    ray_top_z_ = top + 1;
    // In the mesh's order, so that Embree's primID is our TriangleId.
    for (TriangleId t = 0; t < mesh.triangle_count(); ++t)
        std::copy_n(mesh.triangle(t).begin(), 3, indices + 3 * size_t{t});

    rtcCommitGeometry(geometry.get());
    Check("rtcCommitGeometry");
    rtcAttachGeometry(scene_.get(), geometry.get());  // the scene keeps its own reference
    Check("rtcAttachGeometry");
    rtcCommitScene(scene_.get());
    Check("rtcCommitScene");
    committed_bytes_ = static_cast<size_t>(std::max<int64_t>(0, state_->current_bytes.load()));
    peak_bytes_ = static_cast<size_t>(std::max<int64_t>(0, state_->peak_bytes.load()));
}

EmbreeLocator::~EmbreeLocator() {
    // Explicitly in this order (the members would do the same): the scene holds the device.
    scene_.reset();
    device_.reset();
}

Locator::Found EmbreeLocator::Find(const Session&, LatticePoint q, LocateCost& cost) const {
    // One vertical ray per query, for the point only. No segment cast for the blocked rule: a
    // ray reports the first surface it hits, while the rule needs every triangle the path
    // crosses in plan view (a ray along the path near the ground would hit hills, or nothing).
    // Locator::Follow walks the path through the neighbours instead, exactly, which is what the
    // service guarantees for every locator.
    cost.zone = Zone::kIndex;  // Embree's node and triangle tests are not exposed: left 0
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit hit{};
    hit.ray.org_x = static_cast<float>(q.x * quantum_);
    hit.ray.org_y = static_cast<float>(q.y * quantum_);
    hit.ray.org_z = ray_top_z_;
    hit.ray.dir_x = 0;
    hit.ray.dir_y = 0;
    hit.ray.dir_z = -1;
    hit.ray.tnear = 0;
    hit.ray.tfar = std::numeric_limits<float>::infinity();
    hit.ray.mask = 0xffffffffu;
    hit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    hit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_.get(), &context, &hit);
    if (hit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return {};
    return {hit.hit.primID};
}

}  // namespace terrain
