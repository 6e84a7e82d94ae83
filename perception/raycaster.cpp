#include "perception/raycaster.h"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.h"

namespace wts {
namespace {

// The process-wide Embree device: created on first use (thread-safe static initialisation), released at exit.
// The error callback records Embree's message so that failures surface as one readable exception.
class EmbreeDevice {
 public:
  EmbreeDevice() : device_(rtcNewDevice(nullptr)) {
    if (!device_) {
      throw InternalError("Embree: rtcNewDevice failed (error code " +
                          std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")");
    }
    rtcSetDeviceErrorFunction(device_, &EmbreeDevice::Record, this);
  }
  ~EmbreeDevice() { rtcReleaseDevice(device_); }
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  RTCDevice get() const { return device_; }

  // Throws InternalError("Embree: <what>: <message>") if an error is pending on this thread.
  void Check(const std::string& what) const {
    const RTCError code = rtcGetDeviceError(device_);
    if (code == RTC_ERROR_NONE) return;
    std::lock_guard<std::mutex> lock(mutex_);
    throw InternalError(
        "Embree: " + what + ": " +
        (last_message_.empty() ? "error code " + std::to_string(static_cast<int>(code)) : last_message_));
  }

 private:
  static void Record(void* user, RTCError code, const char* message) {
    auto* self = static_cast<EmbreeDevice*>(user);
    std::lock_guard<std::mutex> lock(self->mutex_);
    self->last_message_ = message ? message : "error code " + std::to_string(static_cast<int>(code));
  }

  RTCDevice device_;
  mutable std::mutex mutex_;
  std::string last_message_;
};

EmbreeDevice& Device() {
  static EmbreeDevice device;
  return device;
}

// Owner of an RTCScene (rtcReleaseScene on destruction).
class SceneHandle {
 public:
  explicit SceneHandle(RTCScene scene) : scene_(scene) {}
  ~SceneHandle() {
    if (scene_) rtcReleaseScene(scene_);
  }
  SceneHandle(const SceneHandle&) = delete;
  SceneHandle& operator=(const SceneHandle&) = delete;
  RTCScene get() const { return scene_; }

 private:
  RTCScene scene_;
};

// Owner of an RTCGeometry while it is being filled; the scene keeps its own reference once attached.
class GeometryHandle {
 public:
  explicit GeometryHandle(RTCGeometry geometry) : geometry_(geometry) {}
  ~GeometryHandle() {
    if (geometry_) rtcReleaseGeometry(geometry_);
  }
  GeometryHandle(const GeometryHandle&) = delete;
  GeometryHandle& operator=(const GeometryHandle&) = delete;
  RTCGeometry get() const { return geometry_; }

 private:
  RTCGeometry geometry_;
};

// Equal-distance hits. Where two faces meet a ray at the same distance (boards that overlap with coplanar
// faces, as a drawer's side board running up through the cabinet top, seen from above), which one Embree
// reports is not defined: it depends on the order its traversal meets them and on the last bits of each
// face's computed t, and both vary with the BVH, which is not reproducible from run to run. A pixel's segment
// is therefore defined here as the smallest id among the faces within kTieTolerance (relative) of the nearest
// hit, found by a second, occlusion query over [t (1 - tol), t (1 + tol)] whose filter records every hit's
// id and rejects it, so that Embree reports all of them whatever its order. 1e-5 is 10 um at 1 m: far below
// any depth noise, far above float rounding in t. The second query runs only for hits on a geometry that has
// a face coplanar with, facing the same way as, and overlapping a face of another geometry
// (TieProneSegments): an area of equal distances needs such a pair, and most scenes have few (drawer
// boards), so it costs little.
// Faces that cross at a line (not coplanar) still meet at equal distance along that line, in a band of
// rounding width; such pixels are not resolved by this rule.
constexpr float kTieTolerance = 1e-5f;

struct TieContext {
  RTCIntersectContext context;  // first member: the filter gets a pointer to it back and casts to this type
  unsigned smallest[16];        // per ray id (the packet lane; 0 for single rays)

  explicit TieContext(RTCIntersectContextFlags flags) {
    rtcInitIntersectContext(&context);
    context.flags = flags;
  }
};

void RecordSmallestGeometry(const RTCFilterFunctionNArguments* args) {
  // Every occlusion query in this file passes a TieContext (RenderTileRow, CastRay).
  auto* tie = reinterpret_cast<TieContext*>(const_cast<RTCIntersectContext*>(args->context));
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    const unsigned id = RTCRayN_id(args->ray, args->N, i) & 15u;
    tie->smallest[id] = std::min(tie->smallest[id], RTCHitN_geomID(args->hit, args->N, i));
    args->valid[i] = 0;  // rejected: the query goes on to every other hit in the interval
  }
}

// A triangle in W with its geometry id, for TieProneSegments.
struct WorldTriangle {
  Eigen::Vector3f a, b, c, n;  // vertices and unit normal (zero for a degenerate triangle)
  Eigen::AlignedBox3f box;
  unsigned geom = 0;
};

// Whether coplanar triangles t and u share an area wider than `gap` (separating-axis test in t's plane, on
// the six edge normals): faces that only abut, as boards side by side, do not.
bool OverlapInPlane(const WorldTriangle& t, const WorldTriangle& u, float gap) {
  const std::array<Eigen::Vector3f, 3> tv = {t.a, t.b, t.c}, uv = {u.a, u.b, u.c};
  for (const auto* edges : {&tv, &uv}) {
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3f axis = t.n.cross((*edges)[(e + 1) % 3] - (*edges)[e]);
      const float length = axis.norm();
      if (length == 0.0f) continue;
      float t_lo = std::numeric_limits<float>::infinity(), t_hi = -t_lo, u_lo = t_lo, u_hi = -t_lo;
      for (int k = 0; k < 3; ++k) {
        const float a = axis.dot(tv[k]) / length, b = axis.dot(uv[k]) / length;
        t_lo = std::min(t_lo, a);
        t_hi = std::max(t_hi, a);
        u_lo = std::min(u_lo, b);
        u_hi = std::max(u_hi, b);
      }
      if (t_hi <= u_lo + gap || u_hi <= t_lo + gap) return false;
    }
  }
  return true;
}

// Indexed by segment id (geometry id + 1; [0], a miss, is 0): 1 iff geometry g has a face within
// kCoplanarDistance of the plane of, facing the same way as (normals within ~0.1 degree), and overlapping
// (OverlapInPlane) a face of another geometry. Sweep over the boxes sorted by their lower x; O(n log n +
// overlapping pairs).
std::vector<uint8_t> TieProneSegments(std::vector<WorldTriangle> triangles, size_t num_geometries) {
  constexpr float kCoplanarDistance = 2e-5f;  // twice kTieTolerance at 1 m
  constexpr float kParallel = 1.0f - 2e-6f;   // cos of the largest angle between "same-facing" normals
  std::vector<uint8_t> prone(num_geometries + 1, 0);
  std::sort(triangles.begin(), triangles.end(), [](const WorldTriangle& x, const WorldTriangle& y) {
    return x.box.min().x() < y.box.min().x() || (x.box.min().x() == y.box.min().x() && x.geom < y.geom);
  });
  auto plane_distance = [](const WorldTriangle& plane, const Eigen::Vector3f& p) {
    return std::abs(plane.n.dot(p - plane.a));
  };
  for (size_t i = 0; i < triangles.size(); ++i) {
    const WorldTriangle& t = triangles[i];
    if (t.n.isZero()) continue;
    for (size_t j = i + 1; j < triangles.size(); ++j) {
      const WorldTriangle& u = triangles[j];
      if (u.box.min().x() > t.box.max().x() + kCoplanarDistance) break;
      if (u.geom == t.geom || u.n.isZero() || t.n.dot(u.n) < kParallel) continue;
      Eigen::AlignedBox3f grown = t.box;
      grown.min().array() -= kCoplanarDistance;
      grown.max().array() += kCoplanarDistance;
      if (!grown.intersects(u.box)) continue;
      if (plane_distance(t, u.a) > kCoplanarDistance || plane_distance(t, u.b) > kCoplanarDistance ||
          plane_distance(t, u.c) > kCoplanarDistance || !OverlapInPlane(t, u, kCoplanarDistance)) {
        continue;
      }
      prone[t.geom + 1] = prone[u.geom + 1] = 1;
    }
  }
  return prone;
}

// One triangle geometry with id `geom_id`: the mesh's vertices mapped to W by X_WO, stored as float.
void AttachMesh(RTCScene scene, const TriMesh& mesh, const Isometry3& X_WO, unsigned geom_id,
                const std::string& what, std::vector<WorldTriangle>* triangles) {
  CheckMeshValid(mesh, what);
  EmbreeDevice& device = Device();
  GeometryHandle geometry(rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE));
  device.Check("rtcNewGeometry for " + what);
  auto* p_W = static_cast<float*>(rtcSetNewGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_VERTEX, 0,
                                                          RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                          static_cast<size_t>(mesh.NumVertices())));
  auto* tri = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_INDEX, 0,
                                                             RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                             static_cast<size_t>(mesh.NumFaces())));
  device.Check("vertex and index buffers for " + what);
  for (int i = 0; i < mesh.NumVertices(); ++i) {
    const Vec3 p = X_WO * mesh.V.col(i);
    for (int c = 0; c < 3; ++c) p_W[3 * i + c] = static_cast<float>(p[c]);
  }
  for (int f = 0; f < mesh.NumFaces(); ++f) {
    for (int c = 0; c < 3; ++c) tri[3 * f + c] = static_cast<unsigned>(mesh.F(c, f));
    WorldTriangle w;
    const auto vertex = [&](int c) { return Eigen::Map<const Eigen::Vector3f>(p_W + 3 * mesh.F(c, f)); };
    w.a = vertex(0);
    w.b = vertex(1);
    w.c = vertex(2);
    const Eigen::Vector3f n = (w.b - w.a).cross(w.c - w.a);
    w.n = n.norm() > 0.0f ? Eigen::Vector3f(n.normalized()) : Eigen::Vector3f::Zero();
    w.box.extend(w.a);
    w.box.extend(w.b);
    w.box.extend(w.c);
    w.geom = geom_id;
    triangles->push_back(w);
  }
  rtcSetGeometryOccludedFilterFunction(geometry.get(), &RecordSmallestGeometry);
  rtcCommitGeometry(geometry.get());
  rtcAttachGeometryByID(scene, geometry.get(), geom_id);
  device.Check("attaching " + what);
}

// Per-render constants of the primary rays, in float as Embree wants them. Ray for pixel (u, v):
// dir_W = R_WC * ((u + 0.5 - cx) / fx, (v + 0.5 - cy) / fy, 1), so the hit distance t is the z-depth.
struct RayFrame {
  float org[3];
  float x_axis[3], y_axis[3], z_axis[3];  // columns of R_WC
  float inv_fx, inv_fy, cx, cy;
  float min_depth, max_depth;

  explicit RayFrame(const DepthCamera& camera) {
    const Mat3 R_WC = camera.X_WC.linear();
    const Vec3 p_WC = camera.X_WC.translation();
    for (int c = 0; c < 3; ++c) {
      org[c] = static_cast<float>(p_WC[c]);
      x_axis[c] = static_cast<float>(R_WC(c, 0));
      y_axis[c] = static_cast<float>(R_WC(c, 1));
      z_axis[c] = static_cast<float>(R_WC(c, 2));
    }
    inv_fx = static_cast<float>(1.0 / camera.K.fx);
    inv_fy = static_cast<float>(1.0 / camera.K.fy);
    cx = static_cast<float>(camera.K.cx);
    cy = static_cast<float>(camera.K.cy);
    min_depth = static_cast<float>(camera.min_depth);
    max_depth = static_cast<float>(camera.max_depth);
  }
};

constexpr int kTile = 4;  // 4x4 pixel tiles = one RTCRayHit16 packet; lane k is pixel (k % 4, k / 4)

// The 16 lanes of a packet as Eigen arrays over Embree's SoA fields, so that ray generation and the incidence
// computation run as SIMD code (the build does not use -march=native, and GCC -O2 left these loops scalar).
using Lanes = Eigen::Array<float, 16, 1>;
using LanesMap = Eigen::Map<Lanes, Eigen::Aligned64>;
using ConstLanesMap = Eigen::Map<const Lanes, Eigen::Aligned64>;

// (16) tile column and row of each lane.
const Lanes& LaneColumns() {
  static const Lanes columns =
      Lanes::NullaryExpr([](Eigen::Index k) { return static_cast<float>(k % kTile); });
  return columns;
}
const Lanes& LaneRows() {
  static const Lanes rows = Lanes::NullaryExpr([](Eigen::Index k) { return static_cast<float>(k / kTile); });
  return rows;
}

// Traces the tiles of one tile row (image rows 4 * tile_row .. +3) into *image. Everything a lane writes
// depends only on its own pixel, so the image is the same whichever thread renders which row.
// prone_segment[id]: whether segment id (geometry id + 1; [0] = miss, 0) is tie-prone.
void RenderTileRow(RTCScene scene, const uint8_t* prone_segment, const RayFrame& f, int tile_row,
                   DepthImage* image) {
  const int width = image->width, height = image->height;
  const int v0 = tile_row * kTile;
  const int rows = std::min(kTile, height - v0);
  alignas(64) int valid[16];
  alignas(64) float depth[16], cos_incidence[16];  // (16) lane results, written to the image by tile rows
  alignas(64) uint16_t segment[16];
  RTCRayHit16 packet;
  // Fields Embree does not write: set once per tile row. y: camera-frame y of each lane's ray.
  const Lanes y = (LaneRows() + (static_cast<float>(v0) + 0.5f - f.cy)) * f.inv_fy;
  for (int k = 0; k < 16; ++k) {
    packet.ray.org_x[k] = f.org[0];
    packet.ray.org_y[k] = f.org[1];
    packet.ray.org_z[k] = f.org[2];
    packet.ray.tnear[k] = 0.0f;
    packet.ray.time[k] = 0.0f;
    packet.ray.mask[k] = ~0u;
    packet.ray.id[k] = static_cast<unsigned>(k);
    packet.ray.flags[k] = 0;
    packet.hit.Ng_x[k] = packet.hit.Ng_y[k] = packet.hit.Ng_z[k] = 0.0f;  // defined values in lanes that miss
  }
  LanesMap dir_x(packet.ray.dir_x), dir_y(packet.ray.dir_y), dir_z(packet.ray.dir_z), tfar(packet.ray.tfar);
  const ConstLanesMap ng_x(packet.hit.Ng_x), ng_y(packet.hit.Ng_y), ng_z(packet.hit.Ng_z);
  alignas(64) int probe_valid[16];
  RTCRay16 probe;  // the equal-distance query: same rays, over [t (1 - tol), t (1 + tol)] of each lane's hit
  for (int k = 0; k < 16; ++k) {
    probe.org_x[k] = f.org[0];
    probe.org_y[k] = f.org[1];
    probe.org_z[k] = f.org[2];
    probe.time[k] = 0.0f;
    probe.mask[k] = ~0u;
    probe.id[k] = static_cast<unsigned>(k);
    probe.flags[k] = 0;
  }
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  TieContext tie(RTC_INTERSECT_CONTEXT_FLAG_COHERENT);
  for (int u0 = 0; u0 < width; u0 += kTile) {
    const int cols = std::min(kTile, width - u0);
    for (int k = 0; k < 16; ++k) {
      valid[k] = (k % kTile < cols && k / kTile < rows) ? -1 : 0;  // partial tiles at the right and bottom
      packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    }
    const Lanes x = (LaneColumns() + (static_cast<float>(u0) + 0.5f - f.cx)) * f.inv_fx;
    dir_x = f.z_axis[0] + x * f.x_axis[0] + y * f.y_axis[0];
    dir_y = f.z_axis[1] + x * f.x_axis[1] + y * f.y_axis[1];
    dir_z = f.z_axis[2] + x * f.x_axis[2] + y * f.y_axis[2];
    tfar.setConstant(f.max_depth);
    rtcIntersect16(valid, scene, &context, &packet);
    // |cos| = |n.d| / (|n| |d|) from the unnormalised geometric normal (stale or NaN in lanes that missed:
    // unused).
    LanesMap cos_lanes(cos_incidence);
    cos_lanes =
        (ng_x * dir_x + ng_y * dir_y + ng_z * dir_z).abs() /
        ((ng_x.square() + ng_y.square() + ng_z.square()) * (dir_x.square() + dir_y.square() + dir_z.square()))
            .sqrt();
    uint8_t any_prone = 0;
    for (int k = 0; k < 16; ++k) {
      const unsigned geom = packet.hit.geomID[k];
      const bool hit = geom != RTC_INVALID_GEOMETRY_ID;
      depth[k] = (hit && tfar[k] >= f.min_depth) ? tfar[k] : 0.0f;  // too close: no return, segment kept
      segment[k] = static_cast<uint16_t>(geom + 1);                 // a miss (~0u) wraps to 0
      cos_incidence[k] = hit ? cos_incidence[k] : 0.0f;
      any_prone |= prone_segment[segment[k]];
    }
    if (any_prone != 0) {  // rare: the equal-distance query for the lanes that hit a tie-prone segment
      for (int k = 0; k < 16; ++k) {
        probe_valid[k] = prone_segment[segment[k]] != 0 ? -1 : 0;
        tie.smallest[k] = packet.hit.geomID[k];
        probe.dir_x[k] = packet.ray.dir_x[k];
        probe.dir_y[k] = packet.ray.dir_y[k];
        probe.dir_z[k] = packet.ray.dir_z[k];
        probe.tnear[k] = tfar[k] * (1.0f - kTieTolerance);
        probe.tfar[k] = tfar[k] * (1.0f + kTieTolerance);
      }
      rtcOccluded16(probe_valid, scene, &tie.context, &probe);
      for (int k = 0; k < 16; ++k) {
        if (probe_valid[k] != 0) segment[k] = static_cast<uint16_t>(tie.smallest[k] + 1);
      }
    }
    for (int r = 0; r < rows; ++r) {
      const size_t i = image->Index(u0, v0 + r);
      if (cols == kTile) {  // fixed-size copies compile to single moves
        std::memcpy(image->depth.data() + i, depth + kTile * r, kTile * sizeof(float));
        std::memcpy(image->segment.data() + i, segment + kTile * r, kTile * sizeof(uint16_t));
        std::memcpy(image->cos_incidence.data() + i, cos_incidence + kTile * r, kTile * sizeof(float));
        continue;
      }
      for (int c = 0; c < cols; ++c) {
        image->depth[i + c] = depth[kTile * r + c];
        image->segment[i + c] = segment[kTile * r + c];
        image->cos_incidence[i + c] = cos_incidence[kTile * r + c];
      }
    }
  }
}

void CheckCamera(const DepthCamera& camera) {
  std::string why;
  if (!camera.K.IsValid(&why)) throw InputError("camera '" + camera.name + "': " + why);
  if (!(camera.min_depth >= 0.0 && camera.max_depth > camera.min_depth && std::isfinite(camera.max_depth))) {
    throw InputError("camera '" + camera.name + "': need 0 <= min_depth < max_depth < inf, got " +
                     std::to_string(camera.min_depth) + ", " + std::to_string(camera.max_depth));
  }
  if (!camera.X_WC.matrix().allFinite()) throw InputError("camera '" + camera.name + "': X_WC is not finite");
}

}  // namespace

struct Raycaster::Impl {
  SceneHandle scene{rtcNewScene(Device().get())};
  std::vector<uint8_t> prone_segment;  // see TieProneSegments
};

Raycaster::Raycaster(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  EmbreeDevice& device = Device();
  device.Check("rtcNewScene");
  // Segments in creation order: objects in scene order; a structure contributes one segment per convex part.
  std::vector<WorldTriangle> triangles;
  auto add_segment = [&](const TriMesh& mesh, const SceneObject& object, int object_index, int part) {
    constexpr size_t kMaxSegments = std::numeric_limits<uint16_t>::max();  // ids 1..65535 fit uint16
    if (segments_.size() >= kMaxSegments) {
      throw InputError("scene has more than " + std::to_string(kMaxSegments) + " segments");
    }
    const std::string what =
        "scene object '" + object.name + "'" + (part >= 0 ? " part " + std::to_string(part) : std::string());
    AttachMesh(impl_->scene.get(), mesh, object.X_WO, static_cast<unsigned>(segments_.size()), what,
               &triangles);
    segments_.push_back(SegmentInfo{object_index, part, object.role});
    num_triangles_ += static_cast<size_t>(mesh.NumFaces());
  };
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const SceneObject& object = scene.objects[o];
    const int index = static_cast<int>(o);
    if (object.role == Role::Structure && !object.model.parts.empty()) {
      for (size_t k = 0; k < object.model.parts.size(); ++k) {
        add_segment(object.model.parts[k].hull, object, index, static_cast<int>(k));
      }
    } else {
      add_segment(object.model.mesh, object, index, -1);
    }
  }
  rtcCommitScene(impl_->scene.get());
  device.Check("rtcCommitScene");
  impl_->prone_segment = TieProneSegments(std::move(triangles), segments_.size());
}

Raycaster::~Raycaster() = default;

size_t Raycaster::NumTieProneSegments() const {
  const std::vector<uint8_t>& prone = impl_->prone_segment;
  return static_cast<size_t>(std::count(prone.begin(), prone.end(), uint8_t{1}));
}

void Raycaster::Render(const DepthCamera& camera, DepthImage* image, int threads) const {
  CheckCamera(camera);
  if (threads < 0) throw InputError("Render: threads must be >= 0, got " + std::to_string(threads));
  // Every pixel is written below, so an image of the right size is reused as it is (Resize would zero it).
  const size_t n = static_cast<size_t>(camera.K.width) * camera.K.height;
  if (image->width != camera.K.width || image->height != camera.K.height || image->depth.size() != n ||
      image->segment.size() != n || image->cos_incidence.size() != n) {
    image->Resize(camera.K.width, camera.K.height);
  }
  const RayFrame frame(camera);
  const RTCScene scene = impl_->scene.get();
  const uint8_t* prone_segment = impl_->prone_segment.data();
  const int tile_rows = (camera.K.height + kTile - 1) / kTile;
  if (threads == 1) {
    for (int r = 0; r < tile_rows; ++r) RenderTileRow(scene, prone_segment, frame, r, image);
    return;
  }
  tbb::task_arena arena(threads == 0 ? tbb::task_arena::automatic : threads);
  arena.execute([&] {
    tbb::parallel_for(0, tile_rows, [&](int r) { RenderTileRow(scene, prone_segment, frame, r, image); });
  });
}

double Raycaster::CastRay(const Vec3& origin, const Vec3& dir, uint16_t* segment) const {
  if (!origin.allFinite() || !dir.allFinite() || dir.squaredNorm() == 0.0) {
    throw InputError("CastRay: origin and direction must be finite and the direction non-zero");
  }
  RTCRayHit rayhit;
  rayhit.ray.org_x = static_cast<float>(origin.x());
  rayhit.ray.org_y = static_cast<float>(origin.y());
  rayhit.ray.org_z = static_cast<float>(origin.z());
  rayhit.ray.dir_x = static_cast<float>(dir.x());
  rayhit.ray.dir_y = static_cast<float>(dir.y());
  rayhit.ray.dir_z = static_cast<float>(dir.z());
  rayhit.ray.tnear = 0.0f;
  rayhit.ray.tfar = std::numeric_limits<float>::infinity();
  rayhit.ray.time = 0.0f;
  rayhit.ray.mask = ~0u;
  rayhit.ray.id = 0;
  rayhit.ray.flags = 0;
  rayhit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rayhit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  rtcIntersect1(impl_->scene.get(), &context, &rayhit);
  const bool hit = rayhit.hit.geomID != RTC_INVALID_GEOMETRY_ID;
  if (segment) {
    *segment = static_cast<uint16_t>(rayhit.hit.geomID + 1);  // a miss (~0u) wraps to 0
    if (impl_->prone_segment[*segment] != 0) {                // as in RenderTileRow
      TieContext tie(RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
      tie.smallest[0] = rayhit.hit.geomID;
      RTCRay probe = rayhit.ray;
      probe.id = 0;
      probe.tnear = rayhit.ray.tfar * (1.0f - kTieTolerance);
      probe.tfar = rayhit.ray.tfar * (1.0f + kTieTolerance);
      rtcOccluded1(impl_->scene.get(), &tie.context, &probe);
      *segment = static_cast<uint16_t>(tie.smallest[0] + 1);
    }
  }
  return hit ? static_cast<double>(rayhit.ray.tfar) : std::numeric_limits<double>::infinity();
}

}  // namespace wts
