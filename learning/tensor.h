// Tensor aliases shared by the layers: row-major "one row per item" matrices (docs/network.md conventions)
// and views into the flat parameter/gradient buffers.
#pragma once

#include <Eigen/Core>
#include <cstddef>

namespace wts::learning {

template <typename T>
using MatrixRM = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;  // (rows, cols)
template <typename T>
using MapMatrix = Eigen::Map<MatrixRM<T>>;
template <typename T>
using ConstMapMatrix = Eigen::Map<const MatrixRM<T>>;
template <typename T>
using MapVector = Eigen::Map<Eigen::Matrix<T, Eigen::Dynamic, 1>>;
template <typename T>
using ConstMapVector = Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 1>>;
template <typename T>
using MatrixN3 = Eigen::Matrix<T, Eigen::Dynamic, 3, Eigen::RowMajor>;  // (N, 3) points
using IndexMatrix = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using IndexVector = Eigen::Matrix<int, Eigen::Dynamic, 1>;

// A (rows, cols) tensor at `offset` inside a flat buffer (parameters, gradients, Adam moments share layouts).
struct TensorRef {
  std::size_t offset = 0;
  int rows = 0;
  int cols = 0;
  template <typename T>
  ConstMapMatrix<T> Of(const T* base) const {
    return ConstMapMatrix<T>(base + offset, rows, cols);
  }
  template <typename T>
  MapMatrix<T> Of(T* base) const {
    return MapMatrix<T>(base + offset, rows, cols);
  }
  // Vectors (biases, attention vectors) are stored as (n, 1).
  template <typename T>
  ConstMapVector<T> Vec(const T* base) const {
    return ConstMapVector<T>(base + offset, static_cast<Eigen::Index>(rows) * cols);
  }
  template <typename T>
  MapVector<T> Vec(T* base) const {
    return MapVector<T>(base + offset, static_cast<Eigen::Index>(rows) * cols);
  }
};

}  // namespace wts::learning
