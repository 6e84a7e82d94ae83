#pragma once
// Depth noise and segmentation distortion, so simulated observations look like a real D435 and a real
// segmenter (paper: noise per Handa et al. 2014, distorted ground-truth segmentation).
#include <cstdint>
#include <string>

#include "geometry/camera.h"
#include "perception/depth_image.h"

namespace wts {

enum class NoiseModel : uint8_t {
  None = 0,  // exact depth
  Gaussian,  // axial Gaussian, sigma from Nguyen, Izadi, Lovell 2012 (depth and incidence angle)
  Stereo,    // sigma_Z = Z^2 sigma_sub / (f B)  (active stereo, D435: B = 50 mm, sigma_sub = 0.08 px)
  Kinect,    // Handa et al. 2014 with Barron & Malik 2013: pixel shift, disparity quantisation (simkinect)
};
const char* ToString(NoiseModel model);
NoiseModel ParseNoiseModel(const std::string& name);  // "none|gaussian|stereo|kinect"; throws InputError

struct NoiseOptions {
  NoiseModel model = NoiseModel::None;
  double stereo_baseline = 0.050;  // m
  double stereo_subpixel = 0.08;   // px
  double kinect_shift_px = 0.5;    // std of the pixel shift
  double grazing_drop_deg = 8.0;   // drop returns within this angle of grazing incidence (0 = off)
  int boundary_px = 2;             // segmentation distortion band at boundaries (0 = off)
  double boundary_flip = 0.35;     // probability a band pixel takes a neighbour's label
};

// Model axial standard deviation (m) at depth z and incidence angle theta (radians, 0 = head-on), for the
// models that have a closed form (Gaussian, Stereo); 0 for None; NaN for Kinect (quantised, no closed form).
double AxialSigma(const NoiseOptions& options, const CameraIntrinsics& K, double z, double theta);

// Applies the depth noise model and grazing-incidence dropout in place. Counter-based randomness keyed by
// `key`: identical output whatever the thread count. NoiseModel::None leaves the image untouched (no dropout
// either). Dropout (|cos incidence| < sin(grazing_drop_deg)) sets depth 0; for Kinect it is applied to the
// clean depth before the pixel shift. Returns whose noisy depth is <= 0 or whose sigma is infinite become 0.
// Throws InputError for invalid options or inconsistent image buffers.
void ApplyDepthNoise(const NoiseOptions& options, const CameraIntrinsics& K, uint64_t key, DepthImage* image);

// Distorts the segment ids near segment boundaries (including object/background edges) in place: a pixel
// within boundary_px (4-connected distance < boundary_px) of a boundary pixel (one with a 4-neighbour of
// another id) takes, with probability boundary_flip, the id from across its nearest boundary. Depth
// untouched.
void DistortSegmentation(const NoiseOptions& options, uint64_t key, DepthImage* image);

}  // namespace wts
