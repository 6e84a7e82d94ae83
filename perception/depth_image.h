#pragma once
// A rendered depth image with a per-pixel segment id, row-major (v * width + u).
#include <cstdint>
#include <vector>

namespace wts {

struct DepthImage {
  int width = 0, height = 0;
  std::vector<float> depth;          // (H*W) z-depth in the camera frame, metres; 0 = no return
  std::vector<uint16_t> segment;     // (H*W) 0 = nothing hit, else 1 + index into Raycaster::Segments()
  std::vector<float> cos_incidence;  // (H*W) |cos| of the angle between the ray and the surface normal

  void Resize(int w, int h) {  // reuses capacity (first touch of fresh memory is slow)
    width = w;
    height = h;
    depth.assign(static_cast<size_t>(w) * h, 0.0f);
    segment.assign(static_cast<size_t>(w) * h, 0);
    cos_incidence.assign(static_cast<size_t>(w) * h, 0.0f);
  }
  size_t Index(int u, int v) const { return static_cast<size_t>(v) * width + u; }
};

}  // namespace wts
