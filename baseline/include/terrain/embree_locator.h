// A ray-casting baseline: Embree 3 shoots one vertical ray per query at the whole mesh (in the
// spirit of the paper's "Performer collision detection" column, with a modern BVH).
#pragma once

#include <embree3/rtcore.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include "terrain/locator.h"

namespace terrain {

// The whole mesh as one Embree triangle geometry, primID == TriangleId. Vertices are float32 in
// local metres from the lattice origin (the footprint's centre): x = lattice.x * quantum,
// y = lattice.y * quantum, z = height. So float precision follows the terrain's extent, not its
// eastings (2e7 m in a global float would leave 2 m steps).
//
// Its answers are float32 ray hits, not the exact lattice predicate: on a shared edge or vertex
// it may return the neighbouring triangle (same height there), and exactly on the footprint's
// border it may miss. Locator::Follow applies the blocked rule along the path as for any
// locator that jumps.
//
// The constructor throws std::runtime_error when Embree cannot create the device or build the
// scene (unlike the core, which never throws: this is built once at start-up). Queries are
// thread-safe (rtcIntersect1 on a committed scene).
class EmbreeLocator final : public Locator {
  public:
    explicit EmbreeLocator(const Terrain& terrain);
    ~EmbreeLocator() override;

    [[nodiscard]] std::string_view name() const override { return "embree"; }
    // Bytes Embree holds after the scene's commit (buffers and BVH), by its memory monitor.
    // The device's own start-up allocations (thread pool, before the monitor is set) and this
    // object are not included.
    [[nodiscard]] size_t MemoryBytes() const override { return committed_bytes_; }
    // The most Embree held at once while building (temporary build data included).
    [[nodiscard]] size_t peak_bytes() const { return peak_bytes_; }

  protected:
    [[nodiscard]] Found Find(const Session& session, LatticePoint q,
                             LocateCost& cost) const override;

  private:
    // What Embree's callbacks write: at a fixed address (they get a pointer to it) and
    // thread-safe (the BVH builder allocates from several threads).
    struct DeviceState {
        std::atomic<int64_t> current_bytes{0};
        std::atomic<int64_t> peak_bytes{0};
        std::mutex error_mutex;
        std::string last_error;  // Embree's message for the latest error, if it gave one
    };
    struct DeviceDeleter {
        void operator()(RTCDeviceTy* device) const { rtcReleaseDevice(device); }
    };
    struct SceneDeleter {
        void operator()(RTCSceneTy* scene) const { rtcReleaseScene(scene); }
    };

    static bool OnMemory(void* state, ssize_t bytes, bool post);
    static void OnError(void* state, RTCError code, const char* message);
    // Throws std::runtime_error naming `step` if the device reports an error.
    void Check(const char* step) const;

    // Declared in this order so that they are released scene first, then the device, then the
    // state its callbacks write to (the device reports its frees while it is released).
    std::unique_ptr<DeviceState> state_;
    std::unique_ptr<RTCDeviceTy, DeviceDeleter> device_;
    std::unique_ptr<RTCSceneTy, SceneDeleter> scene_;
    double quantum_ = 1;   // lattice unit in metres: local x = lattice.x * quantum_
    float ray_top_z_ = 0;  // ray origins: above every vertex
    size_t committed_bytes_ = 0;
    size_t peak_bytes_ = 0;
};

}  // namespace terrain
