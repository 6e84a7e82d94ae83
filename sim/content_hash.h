#pragma once
// The canonical content hash behind the record files' fingerprints and checksums (sim/dataset.h,
// sim/demos.h): Mix64 chained over the values' bit patterns, sizes included, so equal content gives equal
// hashes whatever the HDF5 byte layout, the write order or the thread count.
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/rng.h"

namespace wts {

class ContentHasher {
 public:
  explicit ContentHasher(uint64_t tag) : h_(Mix64(tag)) {}
  void Add(uint64_t v) { h_ = Mix64(h_ ^ Mix64(v)); }
  void Add(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    Add(bits);
  }
  void Add(float v) {
    uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    Add(static_cast<uint64_t>(bits));
  }
  void Add(const std::string& s) {
    Add(static_cast<uint64_t>(s.size()));
    for (unsigned char c : s) Add(static_cast<uint64_t>(c));
  }
  void Add(const std::vector<Eigen::Vector3f>& points) {
    Add(static_cast<uint64_t>(points.size()));
    for (const auto& p : points)
      for (int i = 0; i < 3; ++i) Add(p[i]);
  }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_;
};

}  // namespace wts
