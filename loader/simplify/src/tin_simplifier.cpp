// Greedy-insertion TIN simplification (Garland and Heckbert 1995) on CGAL's Delaunay
// triangulation. The only file of the project that includes CGAL: it compiles slowly.
#include "terrain/tin_simplifier.h"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_data_structure_2.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

namespace terrain {
namespace {

constexpr uint32_t kNoSample = std::numeric_limits<uint32_t>::max();
constexpr uint32_t kNotQueued = std::numeric_limits<uint32_t>::max();
// Grid index coordinates stay below 2^24, so every edge function below (products of two
// coordinate differences) is exact in int64 and every coordinate is exact in a double.
constexpr uint32_t kMaxSide = uint32_t{1} << 24;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct VertexInfo {
    uint32_t sample = kNoSample;
    uint32_t output = kNoSample;  // index in the output points, once assigned
};

struct FaceInfo {
    double key = 0;              // priority in the queue: worst error, or infinity (nodata)
    uint32_t worst = kNoSample;  // the face's worst sample that is not a vertex
    uint32_t heap_pos = kNotQueued;
    bool nodata = false;  // the closed face covers a nodata sample: not output
};

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<VertexInfo, Kernel>;
using FaceBase = CGAL::Triangulation_face_base_with_info_2<FaceInfo, Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, Tds>;
using Face = Delaunay::Face_handle;
using Vertex = Delaunay::Vertex_handle;
using Point = Kernel::Point_2;

int64_t FloorDiv(int64_t a, int64_t b) {
    int64_t q = a / b;
    if (a % b != 0 && ((a < 0) != (b < 0))) --q;
    return q;
}

int64_t CeilDiv(int64_t a, int64_t b) {
    int64_t q = a / b;
    if (a % b != 0 && ((a < 0) == (b < 0))) ++q;
    return q;
}

// Max-heap of faces keyed by FaceInfo::key, with each face's position kept in its info, so a
// re-scanned face moves in place: no stale entries, memory bounded by the number of faces.
class FaceQueue {
  public:
    struct Entry {
        double key;
        Face face;
    };

    [[nodiscard]] bool empty() const { return heap_.empty(); }
    [[nodiscard]] const Entry& top() const { return heap_.front(); }

    // Queues, moves or (key <= 0: nothing to refine) removes `face`.
    void Update(Face face, double key) {
        const uint32_t pos = face->info().heap_pos;
        if (!(key > 0)) {
            if (pos != kNotQueued) Remove(pos);
            return;
        }
        if (pos == kNotQueued) {
            heap_.push_back({key, face});
            SiftUp(heap_.size() - 1);
            return;
        }
        const double old_key = heap_[pos].key;
        heap_[pos].key = key;
        if (key > old_key) {
            SiftUp(pos);
        } else {
            SiftDown(pos);
        }
    }

  private:
    void Place(size_t i, const Entry& e) {
        heap_[i] = e;
        e.face->info().heap_pos = static_cast<uint32_t>(i);
    }
    void SiftUp(size_t i) {
        const Entry e = heap_[i];
        while (i > 0) {
            const size_t parent = (i - 1) / 2;
            if (!(heap_[parent].key < e.key)) break;
            Place(i, heap_[parent]);
            i = parent;
        }
        Place(i, e);
    }
    void SiftDown(size_t i) {
        const Entry e = heap_[i];
        const size_t n = heap_.size();
        while (true) {
            size_t child = 2 * i + 1;
            if (child >= n) break;
            if (child + 1 < n && heap_[child].key < heap_[child + 1].key) ++child;
            if (!(e.key < heap_[child].key)) break;
            Place(i, heap_[child]);
            i = child;
        }
        Place(i, e);
    }
    void Remove(uint32_t pos) {
        heap_[pos].face->info().heap_pos = kNotQueued;
        const Entry last = heap_.back();
        heap_.pop_back();
        if (pos == heap_.size()) return;
        const double old_key = heap_[pos].key;
        Place(pos, last);
        if (last.key > old_key) {
            SiftUp(pos);
        } else {
            SiftDown(pos);
        }
    }

    std::vector<Entry> heap_;
};

struct Corner {
    int64_t c = 0;
    int64_t r = 0;
};

// One face in grid index coordinates: its plane and its scan conversion over the samples.
// Sample ownership: a sample strictly inside belongs to the face; one on an edge shared with
// another finite face belongs to the face that contains it after the symbolic shift
// (+eps, +eps^2), which is exactly one of the two; one on the TIN's border (an edge towards
// the infinite vertex) belongs to its only finite face. Vertices are excluded by the caller.
class FaceScan {
  public:
    FaceScan(const Delaunay& dt, Face f) {
        for (int k = 0; k < 3; ++k) {
            const Point& p = f->vertex(k)->point();
            p_[static_cast<size_t>(k)] = {static_cast<int64_t>(p.x()), static_cast<int64_t>(p.y())};
            // Edge (k, k+1) lies opposite vertex k+2.
            border_[static_cast<size_t>(k)] = dt.is_infinite(f->neighbor((k + 2) % 3));
        }
        const auto d = [](int64_t v) { return static_cast<double>(v); };
        x1_ = d(p_[1].c - p_[0].c);
        y1_ = d(p_[1].r - p_[0].r);
        x2_ = d(p_[2].c - p_[0].c);
        y2_ = d(p_[2].r - p_[0].r);
        inv_det_ = 1 / (x1_ * y2_ - x2_ * y1_);  // the determinant is exact: small integers
    }

    // Sets the corner heights (the raster's) and the plane through them.
    void SetHeights(double z0, double z1, double z2) {
        z0_ = z0;
        const double dz1 = z1 - z0, dz2 = z2 - z0;
        gx_ = (dz1 * y2_ - dz2 * y1_) * inv_det_;
        gy_ = (x1_ * dz2 - x2_ * dz1) * inv_det_;
    }

    // The plane's height at row r (at the first corner's column) and its slope along a row:
    // height(c, r) = RowHeight(r) + gx() * (c - c0()).
    [[nodiscard]] double RowHeight(int64_t r) const {
        return z0_ + gy_ * static_cast<double>(r - p_[0].r);
    }
    [[nodiscard]] double gx() const { return gx_; }
    [[nodiscard]] int64_t c0() const { return p_[0].c; }

    // Calls fn(r, owned_lo, owned_hi, closed_lo, closed_hi) for every row that the closed face
    // meets; the column ranges are inclusive and may be empty (lo > hi). The owned range lies
    // within the closed one.
    template <class RowFn>
    void Rows(RowFn&& fn) const {
        const int64_t r_min = std::min({p_[0].r, p_[1].r, p_[2].r});
        const int64_t r_max = std::max({p_[0].r, p_[1].r, p_[2].r});
        for (int64_t r = r_min; r <= r_max; ++r) {
            int64_t closed_lo = std::numeric_limits<int64_t>::min();
            int64_t closed_hi = std::numeric_limits<int64_t>::max();
            int64_t owned_lo = closed_lo, owned_hi = closed_hi;
            bool empty = false, owned_empty = false;
            for (size_t k = 0; k < 3; ++k) {
                const Corner& p = p_[k];
                const Corner& q = p_[(k + 1) % 3];
                const int64_t ex = q.c - p.c, ey = q.r - p.r;
                // Inside (counter-clockwise): E = ex * (r - p.r) - ey * (c - p.c) >= 0,
                // that is a - b * c >= 0.
                const int64_t a = ex * (r - p.r) + ey * p.c, b = ey;
                if (b > 0) {
                    closed_hi = std::min(closed_hi, FloorDiv(a, b));
                    // On the edge, the shift (+eps) has E' = -b < 0: not ours, unless border.
                    owned_hi = std::min(owned_hi, border_[k] ? FloorDiv(a, b) : FloorDiv(a - 1, b));
                } else if (b < 0) {
                    const int64_t lo = CeilDiv(a, b);
                    closed_lo = std::max(closed_lo, lo);
                    owned_lo = std::max(owned_lo, lo);
                } else if (a < 0) {
                    empty = true;
                } else if (a == 0 && !(ex > 0 || border_[k])) {
                    // The row runs along a horizontal edge: the eps^2 shift decides by ex.
                    owned_empty = true;
                }
            }
            if (empty) continue;
            if (owned_empty) {
                owned_lo = 1;
                owned_hi = 0;
            }
            fn(r, owned_lo, owned_hi, closed_lo, closed_hi);
        }
    }

    // Whether sample (c, r) lies on one of the face's border edges.
    [[nodiscard]] bool OnBorder(int64_t c, int64_t r) const {
        for (size_t k = 0; k < 3; ++k) {
            if (!border_[k]) continue;
            const Corner& p = p_[k];
            const Corner& q = p_[(k + 1) % 3];
            if ((q.c - p.c) * (r - p.r) - (q.r - p.r) * (c - p.c) == 0) return true;
        }
        return false;
    }

  private:
    std::array<Corner, 3> p_;
    std::array<bool, 3> border_{};
    double inv_det_ = 0;
    double x1_ = 0, y1_ = 0, x2_ = 0, y2_ = 0;
    double z0_ = 0, gx_ = 0, gy_ = 0;
};

class Simplifier {
  public:
    Simplifier(const HeightGrid& grid, const SimplifyOptions& options)
        : grid_(grid),
          options_(options),
          columns_(grid.columns),
          heights_(grid.heights.data()),
          is_vertex_(grid.heights.size(), 0) {}

    SimplifyResult Run();

  private:
    [[nodiscard]] double Height(uint32_t sample) const {
        return static_cast<double>(heights_[sample]);
    }
    [[nodiscard]] FaceScan Scan(Face f) const {
        FaceScan scan(dt_, f);
        scan.SetHeights(Height(f->vertex(0)->info().sample), Height(f->vertex(1)->info().sample),
                        Height(f->vertex(2)->info().sample));
        return scan;
    }
    [[nodiscard]] bool HasNodata(int64_t r, int64_t lo, int64_t hi) const {
        if (nodata_prefix_.empty() || lo > hi) return false;
        const size_t row = static_cast<size_t>(r * (columns_ + 1));
        return nodata_prefix_[row + static_cast<size_t>(hi) + 1] !=
               nodata_prefix_[row + static_cast<size_t>(lo)];
    }
    [[nodiscard]] uint32_t SampleAt(int64_t c, int64_t r) const {
        return static_cast<uint32_t>(r * columns_ + c);
    }
    std::string FindStart(std::vector<uint32_t>& start) const;
    void Rescan(Face f);
    void Insert(uint32_t sample, Face hint);
    [[nodiscard]] bool WorstBorderSample(Face& face, uint32_t& sample) const;
    void Finish(SimplifyResult& result);

    const HeightGrid& grid_;
    const SimplifyOptions& options_;
    const int64_t columns_;
    const float* const heights_;
    std::vector<uint8_t> is_vertex_;
    // nodata_prefix_[r * (columns + 1) + c]: nodata samples in row r left of column c; empty
    // when the grid has none.
    std::vector<uint32_t> nodata_prefix_;
    Delaunay dt_;
    FaceQueue queue_;
    uint64_t faces_ = 0;  // finite faces of dt_
    uint64_t valid_samples_ = 0;
};

// The start vertices (see the header): corner-nearest valid samples and the valid samples'
// convex hull. Returns an error, or fills `start`.
std::string Simplifier::FindStart(std::vector<uint32_t>& start) const {
    const int64_t rows = grid_.rows;
    // Leftmost and rightmost valid sample of each row: all the hull needs.
    std::vector<std::pair<int64_t, int64_t>> extremes;  // (c, r)
    int64_t c_min = columns_, c_max = -1, r_min = rows, r_max = -1;
    for (int64_t r = 0; r < rows; ++r) {
        const float* h = heights_ + r * columns_;
        int64_t lo = 0;
        while (lo < columns_ && std::isnan(h[lo])) ++lo;
        if (lo == columns_) continue;
        int64_t hi = columns_ - 1;
        while (std::isnan(h[hi])) --hi;
        extremes.emplace_back(lo, r);
        if (hi != lo) extremes.emplace_back(hi, r);
        c_min = std::min(c_min, lo);
        c_max = std::max(c_max, hi);
        r_min = std::min(r_min, r);
        r_max = std::max(r_max, r);
    }
    if (extremes.size() < 3) return "fewer than 3 valid samples that are not on one line";

    // Nearest valid sample to each corner of the valid samples' bounding box; ties go to the
    // first in row-major order.
    const std::array<std::pair<int64_t, int64_t>, 4> box = {
        {{c_min, r_min}, {c_max, r_min}, {c_max, r_max}, {c_min, r_max}}};
    std::array<int64_t, 4> best_d2;
    best_d2.fill(std::numeric_limits<int64_t>::max());
    std::array<uint32_t, 4> best{};
    for (int64_t r = r_min; r <= r_max; ++r) {
        const float* h = heights_ + r * columns_;
        for (int64_t c = c_min; c <= c_max; ++c) {
            if (std::isnan(h[c])) continue;
            for (size_t k = 0; k < 4; ++k) {
                const int64_t dc = c - box[k].first, dr = r - box[k].second;
                const int64_t d2 = dc * dc + dr * dr;
                if (d2 < best_d2[k]) {
                    best_d2[k] = d2;
                    best[k] = SampleAt(c, r);
                }
            }
        }
    }
    start.assign(best.begin(), best.end());

    // Andrew's monotone chain, strict turns only (collinear border samples are no vertices).
    std::sort(extremes.begin(), extremes.end());
    const auto cross = [](const std::pair<int64_t, int64_t>& o,
                          const std::pair<int64_t, int64_t>& a,
                          const std::pair<int64_t, int64_t>& b) {
        return (a.first - o.first) * (b.second - o.second) -
               (a.second - o.second) * (b.first - o.first);
    };
    std::vector<std::pair<int64_t, int64_t>> hull(2 * extremes.size());
    size_t k = 0;
    for (const auto& p : extremes) {
        while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0) --k;
        hull[k++] = p;
    }
    for (size_t i = extremes.size() - 1, lower = k + 1; i-- > 0;) {
        while (k >= lower && cross(hull[k - 2], hull[k - 1], extremes[i]) <= 0) --k;
        hull[k++] = extremes[i];
    }
    for (size_t i = 0; i + 1 < k; ++i) start.push_back(SampleAt(hull[i].first, hull[i].second));
    std::sort(start.begin(), start.end());
    start.erase(std::unique(start.begin(), start.end()), start.end());
    return {};
}

// Finds the face's worst sample and whether it covers nodata, and requeues it. The hot loop.
void Simplifier::Rescan(Face f) {
    const FaceScan scan = Scan(f);
    double worst_error = -1;  // so that an exact (zero-error) sample still counts as one
    uint32_t worst = kNoSample;
    bool nodata = false;
    const double gx = scan.gx();
    const int64_t c0 = scan.c0();
    scan.Rows([&](int64_t r, int64_t lo, int64_t hi, int64_t closed_lo, int64_t closed_hi) {
        nodata = nodata || HasNodata(r, closed_lo, closed_hi);
        const int64_t row = r * columns_;
        const float* h = heights_ + row;
        const double row_height = scan.RowHeight(r);
        for (int64_t c = lo; c <= hi; ++c) {
            // NaN (nodata) compares false: skipped without a branch of its own.
            const double e = std::fabs(row_height + gx * static_cast<double>(c - c0) -
                                       static_cast<double>(h[c]));
            if (e > worst_error && !is_vertex_[static_cast<size_t>(row + c)]) {
                worst_error = e;
                worst = static_cast<uint32_t>(row + c);
            }
        }
    });
    FaceInfo& info = f->info();
    info.worst = worst;
    info.nodata = nodata;
    // A face over nodata is cleared first, whatever its error, while it holds valid samples.
    info.key = worst == kNoSample ? 0 : nodata ? kInfinity : worst_error;
    queue_.Update(f, info.key);
}

void Simplifier::Insert(uint32_t sample, Face hint) {
    const int64_t c = sample % columns_, r = sample / columns_;
    const Vertex v = dt_.insert(Point(static_cast<double>(c), static_cast<double>(r)), hint);
    v->info().sample = sample;
    is_vertex_[sample] = 1;
    // Every face that the insertion created or changed is incident to the new vertex (the
    // split faces and Lawson's flips all are), so only those need a new scan.
    bool border = false;
    Delaunay::Face_circulator fc = dt_.incident_faces(v), done = fc;
    do {
        if (dt_.is_infinite(fc)) {
            border = true;
            // A split border edge reuses the finite face it split as an infinite one (CGAL
            // inserts in the face, then flips the flat piece with the infinite neighbour).
            queue_.Update(fc, 0);
        } else {
            Rescan(fc);
        }
    } while (++fc != done);
    // An insertion on the border splits one finite face; any other splits two (n faces become
    // n + 2: 2 V - 2 - H with one more vertex, V and H from Euler).
    faces_ += border ? 1 : 2;
}

// The worst valid non-vertex sample on the TIN's border and its face: inserting it adds one
// triangle instead of two. False when the border holds no such sample.
bool Simplifier::WorstBorderSample(Face& face, uint32_t& sample) const {
    double best = -1;
    const Vertex infinite = dt_.infinite_vertex();
    Delaunay::Face_circulator fc = dt_.incident_faces(infinite), done = fc;
    do {
        const int i = fc->index(infinite);
        const Face inner = fc->neighbor(i);
        const Point& a = fc->vertex((i + 1) % 3)->point();
        const Point& b = fc->vertex((i + 2) % 3)->point();
        const int64_t ac = static_cast<int64_t>(a.x()), ar = static_cast<int64_t>(a.y());
        const int64_t dc = static_cast<int64_t>(b.x()) - ac, dr = static_cast<int64_t>(b.y()) - ar;
        const int64_t steps = std::gcd(dc, dr);
        if (steps < 2) continue;
        const FaceScan scan = Scan(inner);
        for (int64_t k = 1; k < steps; ++k) {
            const int64_t c = ac + dc / steps * k, r = ar + dr / steps * k;
            const uint32_t s = SampleAt(c, r);
            if (is_vertex_[s]) continue;
            const double e = std::fabs(scan.RowHeight(r) +
                                       scan.gx() * static_cast<double>(c - scan.c0()) - Height(s));
            if (e > best) {  // NaN: skipped
                best = e;
                face = inner;
                sample = s;
            }
        }
    } while (++fc != done);
    return best >= 0;
}

// The errors over every valid sample, and the output mesh.
void Simplifier::Finish(SimplifyResult& result) {
    double max_error = 0, sum_squares = 0;
    MeshInput& mesh = result.mesh;
    // Counter-clockwise in the output frame: the map (c, r) -> (x, y) mirrors when dx * dy < 0.
    const bool mirror = (grid_.dx < 0) != (grid_.dy < 0);
    for (auto f = dt_.finite_faces_begin(); f != dt_.finite_faces_end(); ++f) {
        const FaceScan scan = Scan(f);
        scan.Rows([&](int64_t r, int64_t lo, int64_t hi, int64_t, int64_t) {
            const int64_t row = r * columns_;
            const double row_height = scan.RowHeight(r);
            for (int64_t c = lo; c <= hi; ++c) {
                const double z = static_cast<double>(heights_[row + c]);
                // Vertices are exact (and a border vertex may be owned by two faces).
                if (std::isnan(z) || is_vertex_[static_cast<size_t>(row + c)]) continue;
                const double e =
                    std::fabs(row_height + scan.gx() * static_cast<double>(c - scan.c0()) - z);
                max_error = std::max(max_error, e);
                sum_squares += e * e;
            }
        });
        if (f->info().nodata) continue;  // holes stay holes
        std::array<uint32_t, 3> t{};
        for (int k = 0; k < 3; ++k) {
            VertexInfo& v = f->vertex(k)->info();
            if (v.output == kNoSample) {
                v.output = static_cast<uint32_t>(mesh.points.size());
                const int64_t c = v.sample % columns_, r = v.sample / columns_;
                mesh.points.push_back({grid_.x0 + static_cast<double>(c) * grid_.dx,
                                       grid_.y0 + static_cast<double>(r) * grid_.dy,
                                       Height(v.sample)});
            }
            t[static_cast<size_t>(k)] = v.output;
        }
        if (mirror) std::swap(t[1], t[2]);
        mesh.triangles.push_back(t);
    }
    // Every valid sample that is not a vertex lies in exactly one finite face (the start hull
    // covers them all), so each was counted once; vertices add zeros.
    result.max_error = max_error;
    result.rms_error = std::sqrt(sum_squares / static_cast<double>(valid_samples_));
    result.inserted_points = dt_.number_of_vertices();
}

SimplifyResult Simplifier::Run() {
    SimplifyResult result;
    const size_t n = grid_.heights.size();
    bool has_nodata = false;
    for (size_t i = 0; i < n; ++i) {
        if (std::isnan(heights_[i])) {
            has_nodata = true;
            continue;
        }
        if (std::isinf(heights_[i])) {
            result.error = "sample " + std::to_string(i) + " has an infinite height";
            return result;
        }
        ++valid_samples_;
    }
    if (has_nodata) {
        nodata_prefix_.resize(size_t{grid_.rows} * (grid_.columns + size_t{1}));
        for (size_t r = 0; r < grid_.rows; ++r) {
            uint32_t* prefix = nodata_prefix_.data() + r * (grid_.columns + size_t{1});
            const float* h = heights_ + r * grid_.columns;
            prefix[0] = 0;
            for (size_t c = 0; c < grid_.columns; ++c)
                prefix[c + 1] = prefix[c] + (std::isnan(h[c]) ? 1u : 0u);
        }
    }

    std::vector<uint32_t> start;
    result.error = FindStart(start);
    if (!result.error.empty()) return result;
    for (const uint32_t s : start) {
        const Vertex v =
            dt_.insert(Point(static_cast<double>(s % columns_), static_cast<double>(s / columns_)));
        v->info().sample = s;
        is_vertex_[s] = 1;
    }
    if (dt_.dimension() != 2) {
        result.error = "fewer than 3 valid samples that are not on one line";
        return result;
    }
    for (auto f = dt_.finite_faces_begin(); f != dt_.finite_faces_end(); ++f) {
        Rescan(f);
        ++faces_;
    }

    const double bound = options_.max_vertical_error;
    const uint64_t target = options_.target_triangles;
    while (!queue_.empty()) {
        const FaceQueue::Entry& top = queue_.top();
        if (bound > 0 && top.key <= bound) break;
        if (target > 0 && faces_ >= target) break;
        Face face = top.face;
        uint32_t sample = face->info().worst;
        if (target > 0 && faces_ + 1 == target) {
            // One short: an interior insertion would overshoot by one, a border one lands on
            // the target. Take the worst border sample unless the worst one is on the border.
            const FaceScan scan(dt_, face);
            if (!scan.OnBorder(sample % columns_, sample / columns_)) {
                Face border_face = face;
                uint32_t border_sample = sample;
                if (WorstBorderSample(border_face, border_sample)) {
                    face = border_face;
                    sample = border_sample;
                }
            }
        }
        Insert(sample, face);
    }
    Finish(result);
    return result;
}

}  // namespace

SimplifyResult SimplifyGrid(const HeightGrid& grid, const SimplifyOptions& options) {
    SimplifyResult result;
    const auto fail = [&result](std::string message) {
        result.error = "SimplifyGrid: " + std::move(message);
        return result;
    };
    if (!std::isfinite(options.max_vertical_error) || options.max_vertical_error < 0)
        return fail("max_vertical_error must be finite and not negative");
    if (options.max_vertical_error == 0 && options.target_triangles == 0)
        return fail("set max_vertical_error or target_triangles (both are 0)");
    if (grid.columns == 0 || grid.rows == 0) return fail("the grid is empty");
    if (grid.columns > kMaxSide || grid.rows > kMaxSide)
        return fail("the grid has more than 2^24 columns or rows");
    const uint64_t samples = uint64_t{grid.columns} * grid.rows;
    if (samples >= kNoSample) return fail("the grid has 2^32 samples or more");
    if (grid.heights.size() != samples)
        return fail("the grid has " + std::to_string(grid.heights.size()) +
                    " heights, not columns x rows = " + std::to_string(samples));
    if (!std::isfinite(grid.x0) || !std::isfinite(grid.y0) || !std::isfinite(grid.dx) ||
        !std::isfinite(grid.dy) || grid.dx == 0 || grid.dy == 0)
        return fail("the grid's origin or spacing is not finite, or a spacing is 0");
    Simplifier simplifier(grid, options);
    result = simplifier.Run();
    if (!result.error.empty()) {
        result.error = "SimplifyGrid: " + result.error;
        result.mesh = {};
    }
    return result;
}

}  // namespace terrain
