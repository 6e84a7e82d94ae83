#include "learning/rotation6d.h"

#include <Eigen/Geometry>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace wts::learning {

namespace {
template <typename T>
struct GramSchmidt {
  Eigen::Matrix<T, 3, 1> a1, a2, b1, u, b2, b3;
  T n1 = 0, nu = 0;  // |a1|, |u|
};

template <typename T>
std::string Describe(const Vector6<T>& x) {
  std::ostringstream s;
  s.precision(17);
  s << "(" << x[0];
  for (int k = 1; k < 6; ++k) s << ", " << x[k];
  s << ")";
  return s.str();
}

template <typename T>
GramSchmidt<T> Orthonormalise(const Vector6<T>& x) {
  if (!x.allFinite()) throw InputError("rotation 6D: non-finite input " + Describe(x));
  GramSchmidt<T> g;
  g.a1 = x.template head<3>();
  g.a2 = x.template tail<3>();
  g.n1 = g.a1.norm();
  if (!(g.n1 >= static_cast<T>(kRotation6dMinNorm)))
    throw InputError("rotation 6D: |a1| = " + std::to_string(static_cast<double>(g.n1)) + " of " +
                     Describe(x) + " is below 1e-12: the first column is undefined");
  g.b1 = g.a1 / g.n1;
  g.u = g.a2 - g.b1.dot(g.a2) * g.b1;
  g.nu = g.u.norm();
  if (!(g.nu >= static_cast<T>(kRotation6dMinNorm)))
    throw InputError("rotation 6D: a2 is parallel to a1 in " + Describe(x) +
                     " (|a2 - (b1.a2) b1| below 1e-12): the second column is undefined");
  g.b2 = g.u / g.nu;
  g.b3 = g.b1.cross(g.b2);
  return g;
}
}  // namespace

template <typename T>
Matrix3<T> Rotation6dToMatrix(const Vector6<T>& x) {
  const GramSchmidt<T> g = Orthonormalise(x);
  Matrix3<T> R;
  R.col(0) = g.b1;
  R.col(1) = g.b2;
  R.col(2) = g.b3;
  return R;
}

template <typename T>
Vector6<T> Rotation6dBackward(const Vector6<T>& x, const Matrix3<T>& dR) {
  const GramSchmidt<T> g = Orthonormalise(x);
  using V3 = Eigen::Matrix<T, 3, 1>;
  V3 db1 = dR.col(0), db2 = dR.col(1);
  const V3 db3 = dR.col(2);
  // b3 = b1 x b2: (d b1 x b2) . db3 = d b1 . (b2 x db3);  (b1 x d b2) . db3 = d b2 . (db3 x b1)
  db1 += g.b2.cross(db3);
  db2 += db3.cross(g.b1);
  // b2 = u / |u|
  const V3 du = (db2 - g.b2 * g.b2.dot(db2)) / g.nu;
  // u = a2 - (b1 . a2) b1
  const T s = g.b1.dot(g.a2);
  const V3 da2 = du - g.b1 * g.b1.dot(du);
  db1 -= s * du + g.a2 * g.b1.dot(du);
  // b1 = a1 / |a1|
  const V3 da1 = (db1 - g.b1 * g.b1.dot(db1)) / g.n1;
  Vector6<T> out;
  out << da1, da2;
  return out;
}

#define WTS_INSTANTIATE(T)                                      \
  template Matrix3<T> Rotation6dToMatrix<T>(const Vector6<T>&); \
  template Vector6<T> Rotation6dBackward<T>(const Vector6<T>&, const Matrix3<T>&);
WTS_INSTANTIATE(float)
WTS_INSTANTIATE(double)
#undef WTS_INSTANTIATE

}  // namespace wts::learning
