// The continuous 6D rotation representation of Zhou et al. 2019 ("On the Continuity of Rotation
// Representations in Neural Networks"): two 3-vectors a1 = x[0:3], a2 = x[3:6] made orthonormal by
// Gram-Schmidt,
//   b1 = a1 / |a1|,  u = a2 - (b1 . a2) b1,  b2 = u / |u|,  b3 = b1 x b2,
// and R = [b1 b2 b3] with b1, b2, b3 as the COLUMNS (Zhou et al.'s convention: R e1 = b1). pytorch3d's
// rotation_6d_to_matrix stacks them as rows, i.e. returns the transpose of this R.
#pragma once

#include <Eigen/Core>

namespace wts::learning {

template <typename T>
using Vector6 = Eigen::Matrix<T, 6, 1>;
template <typename T>
using Matrix3 = Eigen::Matrix<T, 3, 3>;

// Smallest |a1| and |u| accepted: below it the direction is undefined (a1 = 0, or a2 parallel to a1).
inline constexpr double kRotation6dMinNorm = 1e-12;

// R (3, 3) from x. Throws InputError naming the values for a non-finite x or a degenerate pair.
template <typename T>
Matrix3<T> Rotation6dToMatrix(const Vector6<T>& x);

// Vector-Jacobian product: dL/dx (6) from dL/dR (3, 3) at x (recomputes the forward's intermediates).
template <typename T>
Vector6<T> Rotation6dBackward(const Vector6<T>& x, const Matrix3<T>& dR);

}  // namespace wts::learning
