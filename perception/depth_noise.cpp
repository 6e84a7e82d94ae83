#include "perception/depth_noise.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "core/error.h"
#include "core/rng.h"

// Conventions of this file:
// - Noise::None is exact: the image is left untouched, grazing dropout included.
// - Grazing dropout removes a return whose |cos incidence| < sin(grazing_drop_deg). For Kinect it is applied
// to
//   the clean depth before the pixel shift (a surface seen at grazing gives no return to resample from).
// - A return whose model sigma is infinite (exactly grazing, only possible with dropout off) or whose noisy
//   depth is <= 0 becomes "no return" (0); nothing is clamped.
// - Randomness is counter-based, keyed by (key, stream tag, pixel index): independent of threads and order.

namespace wts {
namespace {

constexpr double kHalfPi = 0.5 * std::numbers::pi;
constexpr double kDegToRad = std::numbers::pi / 180.0;

// Stream tags under the caller's key.
enum StreamTag : uint64_t {
  kTagAxial = 1,      // Gaussian / Stereo axial deviate
  kTagShiftU = 2,     // Kinect pixel shift in u
  kTagShiftV = 3,     // Kinect pixel shift in v
  kTagDisparity = 4,  // Kinect disparity deviate
  kTagFlip = 5,       // segmentation: does a band pixel flip
  kTagPick = 6,       // segmentation: which differing neighbour a boundary pixel takes
};

// Nguyen, Izadi, Lovell 2012: sigma_z = 0.0012 + 0.0019 (z - 0.4)^2 for theta up to 60 deg (also used below
// 10 deg, where they did not measure), plus 0.0001/sqrt(z) * theta^2 / (pi/2 - theta)^2 beyond 60 deg. z in
// m.
double NguyenSigma(double z, double theta) {
  double sigma = 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
  if (theta > std::numbers::pi / 3.0) {
    const double g = theta / (kHalfPi - theta);
    sigma += 0.0001 / std::sqrt(z) * g * g;
  }
  return sigma;
}

// Active stereo RMS depth error: sigma_Z = Z^2 sigma_sub / (f B), sigma_sub the subpixel disparity error.
double StereoSigma(const NoiseOptions& o, const CameraIntrinsics& K, double z) {
  return z * z * o.stereo_subpixel / (K.fx * o.stereo_baseline);
}

double ModelSigma(const NoiseOptions& o, const CameraIntrinsics& K, double z, double theta) {
  switch (o.model) {
    case NoiseModel::None:
      return 0.0;
    case NoiseModel::Gaussian:
      return NguyenSigma(z, theta);
    case NoiseModel::Stereo:
      return StereoSigma(o, K, z);
    case NoiseModel::Kinect:
      return std::numeric_limits<double>::quiet_NaN();
  }
  return std::numeric_limits<double>::quiet_NaN();
}

void CheckOptions(const NoiseOptions& o) {
  auto fail = [](const std::string& what) { throw InputError("noise options: " + what); };
  if (!(o.stereo_baseline > 0 && std::isfinite(o.stereo_baseline))) fail("stereo_baseline must be > 0");
  if (!(o.stereo_subpixel >= 0 && std::isfinite(o.stereo_subpixel))) fail("stereo_subpixel must be >= 0");
  if (!(o.kinect_shift_px >= 0 && std::isfinite(o.kinect_shift_px))) fail("kinect_shift_px must be >= 0");
  if (!(o.grazing_drop_deg >= 0 && o.grazing_drop_deg < 90)) fail("grazing_drop_deg must be in [0, 90)");
  if (o.boundary_px < 0 || o.boundary_px > 64) fail("boundary_px must be in [0, 64]");
  if (!(o.boundary_flip >= 0 && o.boundary_flip <= 1)) fail("boundary_flip must be in [0, 1]");
}

void CheckImage(const DepthImage& image, const char* what) {
  const size_t n = static_cast<size_t>(image.width) * static_cast<size_t>(std::max(image.height, 0));
  if (image.width < 0 || image.height < 0 || image.depth.size() != n || image.segment.size() != n ||
      image.cos_incidence.size() != n) {
    throw InputError(std::string(what) + ": depth image buffers do not match its size " +
                     std::to_string(image.width) + "x" + std::to_string(image.height));
  }
}

// Reused per-thread buffers (the first touch of freshly mapped memory is slow).
struct NoiseWorkspace {
  std::vector<float> depth;     // (H*W) clean depth after dropout (Kinect)
  std::vector<uint16_t> ids;    // (H*W) original segment ids
  std::vector<uint8_t> dist;    // (H*W) 4-connected distance to the nearest boundary pixel, capped
  std::vector<uint16_t> other;  // (H*W) the label across that boundary
};
NoiseWorkspace& Workspace() {
  thread_local NoiseWorkspace workspace;
  return workspace;
}

// simkinect step 1: depth sampled at (su, sv) in pixel-index coordinates (pixel centres at integers);
// bilinear if all four neighbours are in the image and valid, else the nearest pixel (clamped to the image).
float ShiftedSample(const std::vector<float>& z, int width, int height, double su, double sv) {
  const int u0 = static_cast<int>(std::floor(su)), v0 = static_cast<int>(std::floor(sv));
  if (u0 >= 0 && v0 >= 0 && u0 + 1 < width && v0 + 1 < height) {
    const size_t i = static_cast<size_t>(v0) * width + u0;
    const float z00 = z[i], z10 = z[i + 1], z01 = z[i + width], z11 = z[i + width + 1];
    if (z00 > 0 && z10 > 0 && z01 > 0 && z11 > 0) {
      const double a = su - u0, b = sv - v0;
      return static_cast<float>((1 - b) * ((1 - a) * z00 + a * z10) + b * ((1 - a) * z01 + a * z11));
    }
  }
  const int un = std::clamp(static_cast<int>(std::lround(su)), 0, width - 1);
  const int vn = std::clamp(static_cast<int>(std::lround(sv)), 0, height - 1);
  return z[static_cast<size_t>(vn) * width + un];
}

// simkinect step 2, in cm: Z' = 35130 / round(35130 / round(Z) + N(0,1)/6 + 0.5). z in m, returns m (0 =
// none).
float KinectQuantise(double z, double normal) {
  constexpr double kDisparityScale = 35130.0;  // simkinect's disparity constant (depth in cm)
  const double z_cm = std::round(z * 100.0);
  if (!(z_cm >= 1.0)) return 0.0f;
  const double q = std::round(kDisparityScale / z_cm + normal / 6.0 + 0.5);
  if (!(q >= 1.0)) return 0.0f;
  return static_cast<float>(kDisparityScale / q / 100.0);
}

}  // namespace

const char* ToString(NoiseModel model) {
  switch (model) {
    case NoiseModel::None:
      return "none";
    case NoiseModel::Gaussian:
      return "gaussian";
    case NoiseModel::Stereo:
      return "stereo";
    case NoiseModel::Kinect:
      return "kinect";
  }
  return "unknown";
}

NoiseModel ParseNoiseModel(const std::string& name) {
  for (NoiseModel m : {NoiseModel::None, NoiseModel::Gaussian, NoiseModel::Stereo, NoiseModel::Kinect}) {
    if (name == ToString(m)) return m;
  }
  throw InputError("noise model '" + name + "': expected none|gaussian|stereo|kinect");
}

double AxialSigma(const NoiseOptions& options, const CameraIntrinsics& K, double z, double theta) {
  if (!(z > 0 && std::isfinite(z)))
    throw InputError("AxialSigma: depth must be finite and > 0, got " + std::to_string(z));
  if (!(theta >= 0 && theta <= kHalfPi))
    throw InputError("AxialSigma: incidence angle must be in [0, pi/2], got " + std::to_string(theta));
  return ModelSigma(options, K, z, theta);
}

void ApplyDepthNoise(const NoiseOptions& options, const CameraIntrinsics& K, uint64_t key,
                     DepthImage* image) {
  CheckOptions(options);
  CheckImage(*image, "ApplyDepthNoise");
  if (options.model == NoiseModel::None) return;
  std::string why;
  if (!K.IsValid(&why)) throw InputError("ApplyDepthNoise: intrinsics: " + why);
  const int width = image->width, height = image->height;
  const size_t n = image->depth.size();
  const float cos_min = static_cast<float>(std::sin(options.grazing_drop_deg * kDegToRad));
  std::vector<float>& depth = image->depth;
  const std::vector<float>& cos_incidence = image->cos_incidence;
  auto dropped = [&](size_t i) { return cos_incidence[i] < cos_min; };

  if (options.model != NoiseModel::Kinect) {
    const uint64_t axial_key = StreamKey({key, kTagAxial});
    for (size_t i = 0; i < n; ++i) {
      if (depth[i] <= 0.0f || dropped(i)) {
        depth[i] = 0.0f;
        continue;
      }
      const double theta = std::acos(std::min(1.0, static_cast<double>(cos_incidence[i])));
      const double sigma = ModelSigma(options, K, depth[i], theta);
      const double z = depth[i] + sigma * HashNormal(axial_key, i);
      depth[i] = (std::isfinite(z) && z > 0.0) ? static_cast<float>(z) : 0.0f;
    }
    return;
  }

  std::vector<float>& clean = Workspace().depth;  // source of the resampling: clean depth after dropout
  clean.resize(n);
  for (size_t i = 0; i < n; ++i) clean[i] = dropped(i) ? 0.0f : depth[i];
  const uint64_t shift_u = StreamKey({key, kTagShiftU}), shift_v = StreamKey({key, kTagShiftV});
  const uint64_t disparity = StreamKey({key, kTagDisparity});
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const size_t i = image->Index(u, v);
      const double su = u + options.kinect_shift_px * HashNormal(shift_u, i);
      const double sv = v + options.kinect_shift_px * HashNormal(shift_v, i);
      const float z = ShiftedSample(clean, width, height, su, sv);
      depth[i] = z > 0.0f ? KinectQuantise(z, HashNormal(disparity, i)) : 0.0f;
    }
  }
}

void DistortSegmentation(const NoiseOptions& options, uint64_t key, DepthImage* image) {
  CheckOptions(options);
  CheckImage(*image, "DistortSegmentation");
  if (options.boundary_px == 0 || options.boundary_flip == 0.0) return;
  const int width = image->width, height = image->height;
  const size_t n = image->segment.size();
  NoiseWorkspace& ws = Workspace();
  ws.ids.assign(image->segment.begin(), image->segment.end());  // decisions read only the original ids
  constexpr uint8_t kFar = std::numeric_limits<uint8_t>::max();
  ws.dist.assign(n, kFar);
  ws.other.assign(n, 0);
  const std::vector<uint16_t>& ids = ws.ids;

  // The 4-neighbours of pixel (u, v) inside the image, in a fixed order (up, left, right, down).
  auto neighbours = [&](int u, int v, std::array<size_t, 4>* out) {
    int count = 0;
    if (v > 0) (*out)[count++] = image->Index(u, v - 1);
    if (u > 0) (*out)[count++] = image->Index(u - 1, v);
    if (u + 1 < width) (*out)[count++] = image->Index(u + 1, v);
    if (v + 1 < height) (*out)[count++] = image->Index(u, v + 1);
    return count;
  };

  // Distance 0: boundary pixels (a 4-neighbour has another id, background 0 included); `other` is one of
  // those ids, picked uniformly by the pixel's key.
  const uint64_t pick_key = StreamKey({key, kTagPick});
  std::array<size_t, 4> nb;
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const size_t i = image->Index(u, v);
      std::array<uint16_t, 4> differing;
      int count = 0;
      for (int k = 0, m = neighbours(u, v, &nb); k < m; ++k) {
        if (ids[nb[k]] != ids[i]) differing[count++] = ids[nb[k]];
      }
      if (count == 0) continue;
      ws.dist[i] = 0;
      ws.other[i] = differing[std::min(count - 1, static_cast<int>(HashUniform(pick_key, i) * count))];
    }
  }
  // Distances 1 .. boundary_px - 1 by layers: a pixel inherits `other` from its first neighbour one layer in.
  for (int layer = 1; layer < options.boundary_px; ++layer) {
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        const size_t i = image->Index(u, v);
        if (ws.dist[i] != kFar) continue;
        for (int k = 0, m = neighbours(u, v, &nb); k < m; ++k) {
          if (ws.dist[nb[k]] == layer - 1) {
            ws.dist[i] = static_cast<uint8_t>(layer);
            ws.other[i] = ws.other[nb[k]];
            break;
          }
        }
      }
    }
  }
  const uint64_t flip_key = StreamKey({key, kTagFlip});
  for (size_t i = 0; i < n; ++i) {
    if (ws.dist[i] < options.boundary_px && HashUniform(flip_key, i) < options.boundary_flip) {
      image->segment[i] = ws.other[i];
    }
  }
}

}  // namespace wts
