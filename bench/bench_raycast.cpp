// Head-camera renders of an env-6 scene (shelf + obstacles; --env for another type): wts::Raycaster::Render
// (depth, segment id and incidence) against a bare rtcIntersect16 COHERENT loop that writes only t, over the
// same triangles, in the same process. Goal: the full renderer at >= 0.8 of the bare loop's speed (bare/full
// time ratio >= 0.8).
//
//   bench_raycast [--benchmark_repetitions=5] [--seed=N] [--env=N (default 6; 4: drawers whose boards
//                 overlap, so that some hits take the equal-distance query, see perception/raycaster.h)]
//
// Allocator: glibc malloc with its default settings (no MALLOC_* tuning, no preload); the image buffers and
// the bare loop's float buffer are allocated once and reused across iterations.
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "geometry/scene.h"
#include "perception/raycaster.h"

namespace wts {
namespace {

uint64_t g_seed = 1;
int g_env = 6;

// The peer: a second Embree device and scene holding the Raycaster's triangles (objects whole, structures
// per convex part), and a loop that only traces and stores t.
class BareEmbree {
 public:
  explicit BareEmbree(const Scene& scene) : device_(rtcNewDevice(nullptr)), scene_(rtcNewScene(device_)) {
    for (const SceneObject& object : scene.objects) {
      if (object.role == Role::Structure && !object.model.parts.empty()) {
        for (const ConvexPart& part : object.model.parts) Add(part.hull, object.X_WO);
      } else {
        Add(object.model.mesh, object.X_WO);
      }
    }
    rtcCommitScene(scene_);
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE) {
      std::fprintf(stderr, "bench_raycast: Embree error building the bare scene\n");
      std::exit(1);
    }
  }
  ~BareEmbree() {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
  }
  BareEmbree(const BareEmbree&) = delete;
  BareEmbree& operator=(const BareEmbree&) = delete;

  // depth: (H*W) ray parameter t (= z-depth), 0 where nothing is hit.
  void Render(const DepthCamera& camera, std::vector<float>* depth) const {
    const int width = camera.K.width, height = camera.K.height;
    const Eigen::Matrix3f R_WC = camera.X_WC.linear().cast<float>();
    const Eigen::Vector3f p_WC = camera.X_WC.translation().cast<float>();
    const float inv_fx = static_cast<float>(1.0 / camera.K.fx),
                inv_fy = static_cast<float>(1.0 / camera.K.fy);
    const float cx = static_cast<float>(camera.K.cx), cy = static_cast<float>(camera.K.cy);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) int valid[16];
    RTCRayHit16 rays;
    std::fill_n(rays.ray.org_x, 16, p_WC.x());
    std::fill_n(rays.ray.org_y, 16, p_WC.y());
    std::fill_n(rays.ray.org_z, 16, p_WC.z());
    std::fill_n(rays.ray.tnear, 16, 0.0f);
    std::fill_n(rays.ray.time, 16, 0.0f);
    std::fill_n(rays.ray.mask, 16, ~0u);
    std::fill_n(rays.ray.id, 16, 0u);
    std::fill_n(rays.ray.flags, 16, 0u);
    for (int top = 0; top < height; top += 4) {
      for (int left = 0; left < width; left += 4) {
        for (int lane = 0; lane < 16; ++lane) {
          const int u = left + (lane & 3), v = top + (lane >> 2);
          valid[lane] = (u < width && v < height) ? -1 : 0;
          const Eigen::Vector3f d_W =
              R_WC * Eigen::Vector3f((u + 0.5f - cx) * inv_fx, (v + 0.5f - cy) * inv_fy, 1.0f);
          rays.ray.dir_x[lane] = d_W.x();
          rays.ray.dir_y[lane] = d_W.y();
          rays.ray.dir_z[lane] = d_W.z();
        }
        std::fill_n(rays.ray.tfar, 16, static_cast<float>(camera.max_depth));
        std::fill_n(rays.hit.geomID, 16, RTC_INVALID_GEOMETRY_ID);
        rtcIntersect16(valid, scene_, &context, &rays);
        for (int lane = 0; lane < 16; ++lane) {
          if (valid[lane]) {
            (*depth)[static_cast<size_t>(top + (lane >> 2)) * width + left + (lane & 3)] =
                rays.hit.geomID[lane] == RTC_INVALID_GEOMETRY_ID ? 0.0f : rays.ray.tfar[lane];
          }
        }
      }
    }
  }

 private:
  void Add(const TriMesh& mesh, const Isometry3& X_WO) {
    RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* p = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.NumVertices()));
    auto* f = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.NumFaces()));
    const Eigen::Matrix3Xf V_W = (X_WO * mesh.V).cast<float>();
    std::memcpy(p, V_W.data(), sizeof(float) * V_W.size());
    const Eigen::Matrix3Xi& F = mesh.F;
    for (Eigen::Index k = 0; k < F.size(); ++k) f[k] = static_cast<unsigned>(F.data()[k]);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene_, geometry);
    rtcReleaseGeometry(geometry);
  }

  RTCDevice device_;
  RTCScene scene_;
};

struct Fixture {
  Scene scene = GenerateScene(EnvSpec{.type = g_env}, g_seed);
  Raycaster raycaster{scene};
  BareEmbree bare{scene};
  DepthCamera camera = HeadCamera(640, 480);
  DepthImage image;          // reused by the full renderer
  std::vector<float> depth;  // reused by the bare loop

  Fixture() {
    depth.assign(static_cast<size_t>(camera.K.width) * camera.K.height, 0.0f);
    raycaster.Render(camera, &image, 1);
    bare.Render(camera, &depth);
    double max_diff = 0.0;
    size_t hits = 0;
    for (size_t i = 0; i < depth.size(); ++i) {
      if (image.segment[i] == 0) continue;
      ++hits;
      if (image.depth[i] > 0)
        max_diff = std::max(max_diff, static_cast<double>(std::abs(image.depth[i] - depth[i])));
    }
    std::printf(
        "scene: env %d seed %llu, %zu objects, %zu segments (%zu tie-prone), %zu triangles; head 640x480: "
        "%.1f %% of pixels hit, max |full - bare| depth %.2g m\n",
        g_env, static_cast<unsigned long long>(g_seed), scene.objects.size(), raycaster.Segments().size(),
        raycaster.NumTieProneSegments(), raycaster.NumTriangles(), 100.0 * hits / depth.size(), max_diff);
  }
};

Fixture& TheFixture() {
  static Fixture fixture;
  return fixture;
}

using Clock = std::chrono::steady_clock;

// Wall-clock counters of the timed loop that started at t0 (plain numbers, so the console shows no unit).
void SetImageCounters(benchmark::State& state, const DepthCamera& camera, Clock::time_point t0) {
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  const double images = static_cast<double>(state.iterations());
  const double rays = static_cast<double>(camera.K.width) * camera.K.height * images;
  state.counters["ms_per_image"] = 1e3 * seconds / images;
  state.counters["Mrays_per_s"] = 1e-6 * rays / seconds;
}

void BM_FullRender(benchmark::State& state) {
  Fixture& f = TheFixture();
  const int threads = static_cast<int>(state.range(0));
  const Clock::time_point t0 = Clock::now();
  for (auto _ : state) {
    f.raycaster.Render(f.camera, &f.image, threads);
    benchmark::DoNotOptimize(f.image.depth.data());
    benchmark::ClobberMemory();
  }
  SetImageCounters(state, f.camera, t0);
}

void BM_BareEmbree16Coherent(benchmark::State& state) {
  Fixture& f = TheFixture();
  const Clock::time_point t0 = Clock::now();
  for (auto _ : state) {
    f.bare.Render(f.camera, &f.depth);
    benchmark::DoNotOptimize(f.depth.data());
    benchmark::ClobberMemory();
  }
  SetImageCounters(state, f.camera, t0);
}

BENCHMARK(BM_FullRender)->ArgName("threads")->Arg(1)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BareEmbree16Coherent)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FullRender)->ArgName("threads")->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// Keeps each run's real time per iteration (the median aggregate when repetitions are on).
class RecordingReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (run.run_type == Run::RT_Iteration || median) {
        std::string name = run.run_name.str();
        if (!median && times_.count(name)) continue;  // first repetition only until the median arrives
        times_[name] = run.GetAdjustedRealTime();
      }
    }
  }
  double Time(const std::string& name) const {
    auto it = times_.find(name);
    return it == times_.end() ? 0.0 : it->second;
  }

 private:
  std::map<std::string, double> times_;
};

// This thread's CPU time in ms: unlike wall time it does not count the time other processes take the core.
double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Medians of `rounds` alternating single-thread renders (full, bare, full, ...), in wall and thread-CPU time:
// the comparison least affected by the machine's drift and by other processes (the same command's time moves
// by 10-40 % between processes on this shared VM, docs/benchmarks.md).
void AlternatingRatio(int rounds) {
  Fixture& f = TheFixture();
  std::vector<double> full_wall, bare_wall, full_cpu, bare_cpu;
  for (int r = 0; r < rounds; ++r) {
    const Clock::time_point t0 = Clock::now();
    const double c0 = ThreadCpuMs();
    f.raycaster.Render(f.camera, &f.image, 1);
    const Clock::time_point t1 = Clock::now();
    const double c1 = ThreadCpuMs();
    f.bare.Render(f.camera, &f.depth);
    const Clock::time_point t2 = Clock::now();
    const double c2 = ThreadCpuMs();
    full_wall.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    bare_wall.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    full_cpu.push_back(c1 - c0);
    bare_cpu.push_back(c2 - c1);
  }
  for (auto [what, full, bare] :
       {std::tuple{"wall", &full_wall, &bare_wall}, std::tuple{"cpu", &full_cpu, &bare_cpu}}) {
    const double m_full = Median(*full), m_bare = Median(*bare);
    std::printf(
        "alternating %d rounds, 1 thread, %s time medians: full %.3f ms, bare %.3f ms, "
        "bare/full time ratio %.3f (goal >= 0.8)\n",
        rounds, what, m_full, m_bare, m_bare / m_full);
  }
}

}  // namespace
}  // namespace wts

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--seed=", 7) == 0) wts::g_seed = std::strtoull(argv[i] + 7, nullptr, 10);
    if (std::strncmp(argv[i], "--env=", 6) == 0) wts::g_env = std::atoi(argv[i] + 6);
  }
  if (wts::g_env < 1 || wts::g_env > 6) {
    std::fprintf(stderr, "bench_raycast: --env must be 1..6, got %d\n", wts::g_env);
    return 2;
  }
  const char* mmap_max = std::getenv("MALLOC_MMAP_MAX_");
  const char* trim = std::getenv("MALLOC_TRIM_THRESHOLD_");
  benchmark::AddCustomContext("allocator", std::string("glibc malloc, MALLOC_MMAP_MAX_=") +
                                               (mmap_max ? mmap_max : "unset") + ", MALLOC_TRIM_THRESHOLD_=" +
                                               (trim ? trim : "unset") + " (none special); buffers reused");
  benchmark::Initialize(&argc, argv);
  wts::RecordingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const double full = reporter.Time("BM_FullRender/threads:1/real_time");
  const double bare = reporter.Time("BM_BareEmbree16Coherent/real_time");
  if (full > 0 && bare > 0) {
    std::printf("benchmark runs, 1 thread: bare/full time ratio %.3f (goal >= 0.8)\n", bare / full);
  }
  wts::AlternatingRatio(41);
  benchmark::Shutdown();
  return 0;
}
