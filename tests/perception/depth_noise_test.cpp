// Depth noise models on synthetic images (measured std vs the closed form), Kinect quantisation, grazing
// dropout, determinism, and segmentation distortion confined to boundary bands.
#include "perception/depth_noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "core/error.h"

namespace wts {
namespace {

DepthImage FlatImage(int width, int height, float z, float cos_incidence = 1.0f) {
  DepthImage image;
  image.Resize(width, height);
  std::fill(image.depth.begin(), image.depth.end(), z);
  std::fill(image.cos_incidence.begin(), image.cos_incidence.end(), cos_incidence);
  std::fill(image.segment.begin(), image.segment.end(), 1);
  return image;
}

NoiseOptions Options(NoiseModel model) {
  NoiseOptions options;
  options.model = model;
  return options;
}

struct ErrorStats {
  double mean = 0, std = 0;
  int returns = 0;
};
ErrorStats Measure(const DepthImage& noisy, const DepthImage& truth) {
  ErrorStats s;
  double sum = 0, sum2 = 0;
  for (size_t i = 0; i < noisy.depth.size(); ++i) {
    if (noisy.depth[i] <= 0) continue;
    const double e = static_cast<double>(noisy.depth[i]) - truth.depth[i];
    sum += e;
    sum2 += e * e;
    ++s.returns;
  }
  s.mean = sum / s.returns;
  s.std = std::sqrt(sum2 / s.returns - s.mean * s.mean);
  return s;
}

const CameraIntrinsics kK = D435Intrinsics(848, 480);

TEST(DepthNoiseTest, AxialSigmaClosedForms) {
  const NoiseOptions gaussian = Options(NoiseModel::Gaussian);
  EXPECT_NEAR(AxialSigma(gaussian, kK, 1.0, 0.0), 0.0012 + 0.0019 * 0.36, 1e-12);
  EXPECT_NEAR(AxialSigma(gaussian, kK, 1.0, 0.5), 0.0012 + 0.0019 * 0.36, 1e-12);  // 29 deg: no extra term
  const double theta = 70.0 * M_PI / 180.0;
  const double extra = 0.0001 / std::sqrt(2.0) * theta * theta / ((M_PI / 2 - theta) * (M_PI / 2 - theta));
  EXPECT_NEAR(AxialSigma(gaussian, kK, 2.0, theta), 0.0012 + 0.0019 * 2.56 + extra, 1e-12);
  // D435 848x480 at 1 m: f ~ 447 px -> ~3.6 mm (sigma_Z = Z^2 sigma_sub / (f B)).
  EXPECT_NEAR(AxialSigma(Options(NoiseModel::Stereo), kK, 1.0, 0.0), 0.08 / (kK.fx * 0.05), 1e-12);
  EXPECT_NEAR(AxialSigma(Options(NoiseModel::Stereo), kK, 1.0, 0.0), 0.0036, 0.0001);
  EXPECT_EQ(AxialSigma(Options(NoiseModel::None), kK, 1.0, 0.0), 0.0);
  EXPECT_TRUE(std::isnan(AxialSigma(Options(NoiseModel::Kinect), kK, 1.0, 0.0)));
  EXPECT_THROW(AxialSigma(gaussian, kK, -1.0, 0.0), InputError);
  EXPECT_THROW(AxialSigma(gaussian, kK, 1.0, 2.0), InputError);
}

TEST(DepthNoiseTest, ParseAndPrintModels) {
  for (NoiseModel m : {NoiseModel::None, NoiseModel::Gaussian, NoiseModel::Stereo, NoiseModel::Kinect}) {
    EXPECT_EQ(ParseNoiseModel(ToString(m)), m);
  }
  EXPECT_THROW(ParseNoiseModel("perlin"), InputError);
}

TEST(DepthNoiseTest, GaussianAndStereoStdMatchAxialSigma) {
  for (NoiseModel model : {NoiseModel::Gaussian, NoiseModel::Stereo}) {
    for (double z : {0.5, 1.5}) {
      for (double theta_deg : {0.0, 70.0}) {
        const float cos_incidence = static_cast<float>(std::cos(theta_deg * M_PI / 180.0));
        const DepthImage truth = FlatImage(400, 400, static_cast<float>(z), cos_incidence);
        DepthImage noisy = truth;
        ApplyDepthNoise(Options(model), kK, 7, &noisy);
        const double sigma = AxialSigma(Options(model), kK, z, std::acos(static_cast<double>(cos_incidence)));
        const ErrorStats s = Measure(noisy, truth);
        SCOPED_TRACE(std::string(ToString(model)) + " z=" + std::to_string(z) +
                     " theta=" + std::to_string(theta_deg));
        EXPECT_EQ(s.returns, 400 * 400);
        EXPECT_NEAR(s.std, sigma, 0.1 * sigma);
        EXPECT_NEAR(s.mean, 0.0, 5.0 * sigma / 400.0);
      }
    }
  }
}

TEST(DepthNoiseTest, NoneIsExact) {
  DepthImage truth = FlatImage(50, 40, 1.0f);
  truth.cos_incidence[3] = 0.01f;  // grazing: None keeps it too
  truth.depth[5] = 0.0f;
  DepthImage noisy = truth;
  ApplyDepthNoise(Options(NoiseModel::None), kK, 1, &noisy);
  EXPECT_TRUE(noisy.depth == truth.depth);
}

// Kinect output depths are 35130 / q cm for an integer q.
void ExpectOnKinectGrid(const DepthImage& image) {
  for (float z : image.depth) {
    if (z == 0.0f) continue;
    const double q = 35130.0 / (100.0 * z);
    ASSERT_NEAR(q, std::round(q), 2e-3) << z;
  }
}

TEST(DepthNoiseTest, KinectQuantisesAndHasSmallMeanError) {
  for (double z : {0.5, 1.0, 1.5}) {
    const DepthImage truth = FlatImage(200, 200, static_cast<float>(z));
    DepthImage noisy = truth;
    ApplyDepthNoise(Options(NoiseModel::Kinect), kK, 3, &noisy);
    ExpectOnKinectGrid(noisy);
    const ErrorStats s = Measure(noisy, truth);
    EXPECT_EQ(s.returns, 200 * 200);
    // The + 0.5 in the rounding biases towards near (z^2 / 35130 m per half disparity step): ~6 mm at 1.5 m.
    EXPECT_LT(std::abs(s.mean), 0.01) << z;
    EXPECT_GT(s.std, 0.0) << z;
  }
  // A ramp: the pixel shift resamples between different depths, values stay on the grid.
  DepthImage ramp = FlatImage(200, 50, 1.0f);
  for (int v = 0; v < ramp.height; ++v) {
    for (int u = 0; u < ramp.width; ++u) ramp.depth[ramp.Index(u, v)] = 0.8f + 0.002f * u;
  }
  DepthImage noisy = ramp;
  ApplyDepthNoise(Options(NoiseModel::Kinect), kK, 3, &noisy);
  ExpectOnKinectGrid(noisy);
  EXPECT_LT(std::abs(Measure(noisy, ramp).mean), 0.01);
}

TEST(DepthNoiseTest, KinectDoesNotBlendAcrossHoles) {
  DepthImage truth = FlatImage(100, 100, 1.0f);
  for (int v = 0; v < 100; ++v) {
    for (int u = 50; u < 100; ++u) truth.depth[truth.Index(u, v)] = 0.0f;  // right half: no return
  }
  NoiseOptions options = Options(NoiseModel::Kinect);
  options.grazing_drop_deg = 0.0;
  DepthImage noisy = truth;
  ApplyDepthNoise(options, kK, 11, &noisy);
  int zeros_left = 0, returns_right = 0;
  for (int v = 0; v < 100; ++v) {
    for (int u = 0; u < 100; ++u) {
      const float z = noisy.depth[noisy.Index(u, v)];
      if (z != 0.0f) {
        EXPECT_NEAR(z, 1.0, 0.02) << u << "," << v;  // never a blend with 0
      }
      if (u < 50 && z == 0.0f) ++zeros_left;
      if (u >= 50 && z != 0.0f) ++returns_right;
      if (u < 48 || u > 51) {
        EXPECT_EQ(z == 0.0f, u >= 50) << u << "," << v;  // shifts are small
      }
    }
  }
  EXPECT_GT(zeros_left + returns_right, 0);  // the edge is ragged
}

TEST(DepthNoiseTest, GrazingDropoutDropsExactlyTheGrazingPixels) {
  DepthImage truth = FlatImage(64, 64, 1.0f);
  const float grazing = static_cast<float>(std::sin(7.0 * M_PI / 180.0));
  const float fine = static_cast<float>(std::sin(9.0 * M_PI / 180.0));
  for (size_t i = 0; i < truth.depth.size(); ++i) truth.cos_incidence[i] = (i % 3 == 0) ? grazing : fine;
  for (NoiseModel model : {NoiseModel::Gaussian, NoiseModel::Stereo}) {
    DepthImage noisy = truth;
    ApplyDepthNoise(Options(model), kK, 5, &noisy);
    for (size_t i = 0; i < noisy.depth.size(); ++i) EXPECT_EQ(noisy.depth[i] == 0.0f, i % 3 == 0) << i;
    NoiseOptions off = Options(model);
    off.grazing_drop_deg = 0.0;
    noisy = truth;
    ApplyDepthNoise(off, kK, 5, &noisy);
    for (float z : noisy.depth) EXPECT_GT(z, 0.0f);
  }
}

TEST(DepthNoiseTest, SameKeySameOutputDifferentKeyDifferent) {
  for (NoiseModel model : {NoiseModel::Gaussian, NoiseModel::Stereo, NoiseModel::Kinect}) {
    const DepthImage truth = FlatImage(64, 48, 1.234f);
    DepthImage a = truth, b = truth, c = truth;
    ApplyDepthNoise(Options(model), kK, 42, &a);
    ApplyDepthNoise(Options(model), kK, 42, &b);
    ApplyDepthNoise(Options(model), kK, 43, &c);
    EXPECT_TRUE(a.depth == b.depth) << ToString(model);
    EXPECT_FALSE(a.depth == c.depth) << ToString(model);
  }
}

// Ids: background 0, a square of 1 (16..47), inside it a square of 2 (28..35).
DepthImage LabelImage() {
  DepthImage image = FlatImage(64, 64, 1.0f);
  for (int v = 0; v < 64; ++v) {
    for (int u = 0; u < 64; ++u) {
      const bool outer = u >= 16 && u < 48 && v >= 16 && v < 48,
                 inner = u >= 28 && u < 36 && v >= 28 && v < 36;
      image.segment[image.Index(u, v)] = inner ? 2 : outer ? 1 : 0;
    }
  }
  return image;
}

// Brute force: is pixel (u, v) within L1 distance `band - 1` of a pixel with a differing 4-neighbour?
bool InBand(const DepthImage& image, int u, int v, int band) {
  auto boundary = [&](int x, int y) {
    const uint16_t id = image.segment[image.Index(x, y)];
    const int dx[] = {1, -1, 0, 0}, dy[] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int nx = x + dx[k], ny = y + dy[k];
      if (nx >= 0 && ny >= 0 && nx < image.width && ny < image.height &&
          image.segment[image.Index(nx, ny)] != id) {
        return true;
      }
    }
    return false;
  };
  for (int y = v - band + 1; y < v + band; ++y) {
    for (int x = u - band + 1; x < u + band; ++x) {
      if (x < 0 || y < 0 || x >= image.width || y >= image.height) continue;
      if (std::abs(x - u) + std::abs(y - v) < band && boundary(x, y)) return true;
    }
  }
  return false;
}

TEST(DepthNoiseTest, SegmentationDistortionStaysInTheBoundaryBand) {
  const DepthImage original = LabelImage();
  for (int band : {1, 2, 3}) {
    NoiseOptions options;
    options.boundary_px = band;
    DepthImage distorted = original;
    DistortSegmentation(options, 9, &distorted);
    int changed = 0, band_pixels = 0;
    for (int v = 0; v < 64; ++v) {
      for (int u = 0; u < 64; ++u) {
        const size_t i = original.Index(u, v);
        const bool in_band = InBand(original, u, v, band);
        band_pixels += in_band;
        if (distorted.segment[i] != original.segment[i]) {
          ++changed;
          EXPECT_TRUE(in_band) << "band " << band << " pixel " << u << "," << v;
        }
      }
    }
    EXPECT_GT(changed, 0.2 * band_pixels) << band;  // flip probability 0.35
    EXPECT_LT(changed, 0.5 * band_pixels) << band;
    EXPECT_TRUE(distorted.depth == original.depth);

    // With flip probability 1 every band pixel changes (to a label from across the boundary).
    options.boundary_flip = 1.0;
    distorted = original;
    DistortSegmentation(options, 9, &distorted);
    for (int v = 0; v < 64; ++v) {
      for (int u = 0; u < 64; ++u) {
        const size_t i = original.Index(u, v);
        EXPECT_EQ(distorted.segment[i] != original.segment[i], InBand(original, u, v, band)) << u << "," << v;
      }
    }
  }
}

TEST(DepthNoiseTest, SegmentationDistortionIsKeyed) {
  const DepthImage original = LabelImage();
  NoiseOptions options;
  DepthImage a = original, b = original, c = original;
  DistortSegmentation(options, 1, &a);
  DistortSegmentation(options, 1, &b);
  DistortSegmentation(options, 2, &c);
  EXPECT_TRUE(a.segment == b.segment);
  EXPECT_FALSE(a.segment == c.segment);
  options.boundary_px = 0;
  DepthImage off = original;
  DistortSegmentation(options, 1, &off);
  EXPECT_TRUE(off.segment == original.segment);
}

TEST(DepthNoiseTest, RejectsBadInput) {
  DepthImage image = FlatImage(8, 8, 1.0f);
  NoiseOptions options = Options(NoiseModel::Gaussian);
  options.boundary_flip = 1.5;
  EXPECT_THROW(DistortSegmentation(options, 0, &image), InputError);
  options = Options(NoiseModel::Gaussian);
  image.depth.resize(3);
  EXPECT_THROW(ApplyDepthNoise(options, kK, 0, &image), InputError);
}

}  // namespace
}  // namespace wts
