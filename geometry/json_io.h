#pragma once
// JSON in and out for this project's files (scene.json, cuboids.json, CLI output): poses as xyz + a 3x3
// rotation (row-major; exact round trip, unlike a quaternion) and a validating reader whose every accessor
// names the file and the JSON path of anything wrong, as one line (InputError). Positions, sizes and
// integers go through the project's bounds (core/bounds.h).
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/bounds.h"
#include "core/error.h"
#include "geometry/scene.h"
#include "geometry/transform.h"

namespace wts {

using Json = nlohmann::ordered_json;

inline Json PoseJson(const Isometry3& X) {
  const Vec3 t = X.translation();
  const Mat3& R = X.linear();
  Json rows = Json::array();
  for (int i = 0; i < 3; ++i) rows.push_back({R(i, 0), R(i, 1), R(i, 2)});
  return Json{{"xyz", {t.x(), t.y(), t.z()}}, {"rotation", rows}};
}

inline Role ParseRoleName(const std::string& name, bool* ok) {
  for (Role role : {Role::Table, Role::Target, Role::Obstacle, Role::Structure})
    if (name == ToString(role)) {
      *ok = true;
      return role;
    }
  *ok = false;
  return Role::Obstacle;
}

struct JsonReader {
  std::string file;
  [[noreturn]] void Fail(const std::string& path, const std::string& what) const {
    throw InputError(file + ": " + path + ": " + what);
  }
  const Json& At(const Json& j, const std::string& key, const std::string& path) const {
    if (!j.is_object()) Fail(path, "expected an object");
    auto it = j.find(key);
    if (it == j.end()) Fail(path + "." + key, "missing");
    return *it;
  }
  double Number(const Json& j, const std::string& path) const {
    if (!j.is_number()) Fail(path, "expected a number");
    const double x = j.get<double>();
    if (!std::isfinite(x)) Fail(path, "not finite");
    return x;
  }
  // An integer in [lo, hi] (default: any int), checked before narrowing.
  int Int(const Json& j, const std::string& path, int lo = std::numeric_limits<int>::min(),
          int hi = std::numeric_limits<int>::max()) const {
    return CheckedInteger<int>(j, lo, hi, file + ": " + path);
  }
  // A position in metres within +-kMaxCoordinate.
  double Coordinate(const Json& j, const std::string& path) const {
    return CheckedCoordinate(Number(j, path), file + ": " + path);
  }
  // A half extent or height in metres within [0, kMaxSize].
  double Size(const Json& j, const std::string& path) const {
    return CheckedSize(Number(j, path), file + ": " + path);
  }
  std::string String(const Json& j, const std::string& path) const {
    if (!j.is_string()) Fail(path, "expected a string");
    return j.get<std::string>();
  }
  Eigen::VectorXd Numbers(const Json& j, int n, const std::string& path) const {
    if (!j.is_array() || static_cast<int>(j.size()) != n)
      Fail(path, "expected " + std::to_string(n) + " numbers");
    Eigen::VectorXd out(n);
    for (int i = 0; i < n; ++i) out[i] = Number(j[i], path + "[" + std::to_string(i) + "]");
    return out;
  }
  // n numbers, each checked by `check` (Coordinate or Size).
  template <class Check>
  Eigen::VectorXd Checked(const Json& j, int n, const std::string& path, Check check) const {
    const Eigen::VectorXd out = Numbers(j, n, path);
    for (int i = 0; i < n; ++i) check(out[i], file + ": " + path + "[" + std::to_string(i) + "]");
    return out;
  }
  Eigen::VectorXd Coordinates(const Json& j, int n, const std::string& path) const {
    return Checked(j, n, path, CheckedCoordinate);
  }
  Eigen::VectorXd Sizes(const Json& j, int n, const std::string& path) const {
    return Checked(j, n, path, CheckedSize);
  }
  Isometry3 Pose(const Json& j, const std::string& path) const {
    const Eigen::VectorXd t = Coordinates(At(j, "xyz", path), 3, path + ".xyz");
    const Json& rows = At(j, "rotation", path);
    if (!rows.is_array() || rows.size() != 3) Fail(path + ".rotation", "expected 3 rows of 3 numbers");
    Mat3 R;
    for (int i = 0; i < 3; ++i)
      R.row(i) = Numbers(rows[i], 3, path + ".rotation[" + std::to_string(i) + "]").transpose();
    if ((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-6 || R.determinant() < 0)
      Fail(path + ".rotation", "not a rotation matrix");
    return MakePose(t, R);
  }
  Role RoleAt(const Json& j, const std::string& path) const {
    const std::string name = String(j, path);
    bool ok = false;
    const Role role = ParseRoleName(name, &ok);
    if (!ok) Fail(path, "unknown role '" + name + "' (expected table, target, obstacle or structure)");
    return role;
  }
};

}  // namespace wts
