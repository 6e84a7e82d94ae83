// ParameterStore: every parameter tensor of a model, registered by name (docs/network.md names, in
// registration order) in ONE contiguous buffer; gradients, Adam's m and v use the same layout
// (one flat buffer: an update is one loop, a checkpoint one array).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "learning/tensor.h"

namespace wts::learning {

enum class ParameterInit {
  kGlorot,  // uniform(-a, a), a = sqrt(6 / (fan_in + fan_out)); a vector of n counts as (1, n) (PyG glorot)
  kZeros,   // biases
};

struct ParameterSpec {
  std::string name;
  int rows = 0;
  int cols = 0;         // 1 for vectors
  bool vector = false;  // shape [rows] in headers and fixtures
  ParameterInit init = ParameterInit::kZeros;
  TensorRef ref;
};

template <typename T>
class ParameterStore {
 public:
  // Registers a (rows, cols) matrix or an n-vector; returns where it lives. Names must be unique.
  TensorRef AddMatrix(const std::string& name, int rows, int cols,
                      ParameterInit init = ParameterInit::kGlorot);
  TensorRef AddVector(const std::string& name, int n, ParameterInit init = ParameterInit::kZeros);

  // Fills every tensor in registration order from one seeded stream (the same values for float and double).
  void Initialize(std::uint64_t seed);

  std::size_t size() const { return static_cast<std::size_t>(values_.size()); }
  const std::vector<ParameterSpec>& specs() const { return specs_; }
  std::vector<std::string> names() const;
  // Index of a tensor by name, or -1.
  int Find(const std::string& name) const;

  T* data() { return values_.data(); }
  const T* data() const { return values_.data(); }
  Eigen::Matrix<T, Eigen::Dynamic, 1>& values() { return values_; }
  const Eigen::Matrix<T, Eigen::Dynamic, 1>& values() const { return values_; }

 private:
  TensorRef Add(const std::string& name, int rows, int cols, bool vector, ParameterInit init);
  std::vector<ParameterSpec> specs_;
  Eigen::Matrix<T, Eigen::Dynamic, 1> values_;  // (P), all tensors back to back
};

}  // namespace wts::learning
