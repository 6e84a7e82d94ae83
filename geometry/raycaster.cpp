#include "geometry/raycaster.h"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>

#include "geometry/error.h"

namespace wts {
namespace {

// The process-wide Embree device: created on first use (thread-safe static initialisation), released at exit.
// The error callback records Embree's message so that failures surface as one readable exception.
class EmbreeDevice {
 public:
  EmbreeDevice() : device_(rtcNewDevice(nullptr)) {
    if (!device_) {
      throw std::runtime_error("Embree: rtcNewDevice failed (error code " +
                               std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")");
    }
    rtcSetDeviceErrorFunction(device_, &EmbreeDevice::Record, this);
  }
  ~EmbreeDevice() { rtcReleaseDevice(device_); }
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  RTCDevice get() const { return device_; }

  // Throws std::runtime_error("Embree: <what>: <message>") if an error is pending on this thread.
  void Check(const std::string& what) const {
    const RTCError code = rtcGetDeviceError(device_);
    if (code == RTC_ERROR_NONE) return;
    std::lock_guard<std::mutex> lock(mutex_);
    throw std::runtime_error("Embree: " + what + ": " +
                             (last_message_.empty() ? "error code " + std::to_string(static_cast<int>(code))
                                                    : last_message_));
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

// One triangle geometry with id `geom_id`: the mesh's vertices mapped to W by X_WO, stored as float.
void AttachMesh(RTCScene scene, const TriMesh& mesh, const Isometry3& X_WO, unsigned geom_id,
                const std::string& what) {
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
  }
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
  static const Lanes columns = Lanes::NullaryExpr([](Eigen::Index k) { return static_cast<float>(k % kTile); });
  return columns;
}
const Lanes& LaneRows() {
  static const Lanes rows = Lanes::NullaryExpr([](Eigen::Index k) { return static_cast<float>(k / kTile); });
  return rows;
}

// Traces the tiles of one tile row (image rows 4 * tile_row .. +3) into *image. Everything a lane writes
// depends only on its own pixel, so the image is the same whichever thread renders which row.
void RenderTileRow(RTCScene scene, const RayFrame& f, int tile_row, DepthImage* image) {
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
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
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
    // |cos| = |n.d| / (|n| |d|) from the unnormalised geometric normal (stale or NaN in lanes that missed: unused).
    LanesMap cos_lanes(cos_incidence);
    cos_lanes = (ng_x * dir_x + ng_y * dir_y + ng_z * dir_z).abs() /
                ((ng_x.square() + ng_y.square() + ng_z.square()) *
                 (dir_x.square() + dir_y.square() + dir_z.square())).sqrt();
    for (int k = 0; k < 16; ++k) {
      const unsigned geom = packet.hit.geomID[k];
      const bool hit = geom != RTC_INVALID_GEOMETRY_ID;
      depth[k] = (hit && tfar[k] >= f.min_depth) ? tfar[k] : 0.0f;  // too close: no return, segment kept
      segment[k] = static_cast<uint16_t>(geom + 1);                  // a miss (~0u) wraps to 0
      cos_incidence[k] = hit ? cos_incidence[k] : 0.0f;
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
};

Raycaster::Raycaster(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  EmbreeDevice& device = Device();
  device.Check("rtcNewScene");
  // Segments in creation order: objects in scene order; a structure contributes one segment per convex part.
  auto add_segment = [&](const TriMesh& mesh, const SceneObject& object, int object_index, int part) {
    constexpr size_t kMaxSegments = std::numeric_limits<uint16_t>::max();  // ids 1..65535 fit uint16
    if (segments_.size() >= kMaxSegments) {
      throw InputError("scene has more than " + std::to_string(kMaxSegments) + " segments");
    }
    const std::string what = "scene object '" + object.name + "'" +
                             (part >= 0 ? " part " + std::to_string(part) : std::string());
    AttachMesh(impl_->scene.get(), mesh, object.X_WO, static_cast<unsigned>(segments_.size()), what);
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
}

Raycaster::~Raycaster() = default;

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
  const int tile_rows = (camera.K.height + kTile - 1) / kTile;
  if (threads == 1) {
    for (int r = 0; r < tile_rows; ++r) RenderTileRow(scene, frame, r, image);
    return;
  }
  tbb::task_arena arena(threads == 0 ? tbb::task_arena::automatic : threads);
  arena.execute([&] {
    tbb::parallel_for(0, tile_rows, [&](int r) { RenderTileRow(scene, frame, r, image); });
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
  if (segment) *segment = hit ? static_cast<uint16_t>(rayhit.hit.geomID + 1) : 0;
  return hit ? static_cast<double>(rayhit.ray.tfar) : std::numeric_limits<double>::infinity();
}

}  // namespace wts
