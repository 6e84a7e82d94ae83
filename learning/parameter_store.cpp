#include "learning/parameter_store.h"

#include <cmath>
#include <random>

#include "core/error.h"

namespace wts::learning {

template <typename T>
TensorRef ParameterStore<T>::Add(const std::string& name, int rows, int cols, bool vector,
                                 ParameterInit init) {
  if (rows <= 0 || cols <= 0) {
    throw InternalError("parameter " + name + ": bad shape (" + std::to_string(rows) + ", " +
                        std::to_string(cols) + ")");
  }
  if (Find(name) >= 0) throw InternalError("parameter " + name + " registered twice");
  ParameterSpec spec;
  spec.name = name;
  spec.rows = rows;
  spec.cols = cols;
  spec.vector = vector;
  spec.init = init;
  spec.ref.offset = size();
  spec.ref.rows = rows;
  spec.ref.cols = cols;
  const Eigen::Index old = values_.size();
  values_.conservativeResize(old + static_cast<Eigen::Index>(rows) * cols);
  values_.tail(values_.size() - old).setZero();
  specs_.push_back(spec);
  return spec.ref;
}

template <typename T>
TensorRef ParameterStore<T>::AddMatrix(const std::string& name, int rows, int cols, ParameterInit init) {
  return Add(name, rows, cols, false, init);
}

template <typename T>
TensorRef ParameterStore<T>::AddVector(const std::string& name, int n, ParameterInit init) {
  return Add(name, n, 1, true, init);
}

template <typename T>
void ParameterStore<T>::Initialize(std::uint64_t seed) {
  // mt19937_64 is fully specified by the standard; the uniform mapping is ours (std distributions are not).
  std::mt19937_64 rng(seed);
  for (const ParameterSpec& s : specs_) {
    auto v = s.ref.Vec(values_.data());
    if (s.init == ParameterInit::kZeros) {
      v.setZero();
      continue;
    }
    // Glorot: fan_in + fan_out = cols + rows for a (out, in) weight, 1 + n for a vector (PyG treats the
    // attention vector as (1, C)).
    const double fans = s.vector ? 1.0 + s.rows : static_cast<double>(s.rows + s.cols);
    const double a = std::sqrt(6.0 / fans);
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;  // [0, 1)
      v[i] = static_cast<T>((2.0 * u - 1.0) * a);
    }
  }
}

template <typename T>
std::vector<std::string> ParameterStore<T>::names() const {
  std::vector<std::string> out;
  out.reserve(specs_.size());
  for (const auto& s : specs_) out.push_back(s.name);
  return out;
}

template <typename T>
int ParameterStore<T>::Find(const std::string& name) const {
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    if (specs_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

template class ParameterStore<float>;
template class ParameterStore<double>;

}  // namespace wts::learning
