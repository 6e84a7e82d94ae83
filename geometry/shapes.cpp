// Primitive closed meshes. All faces are counter-clockwise seen from outside; no duplicate vertices, no
// degenerate faces. Round shapes are surfaces of revolution (MakeRevolved) so that they share one builder.
#include "geometry/shapes.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <unordered_map>

#include "core/error.h"

namespace wts {
namespace {

void CheckPositive(double value, const char* what) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw InputError(std::string(what) + ": expected a positive finite value, got " + std::to_string(value));
  }
}

void CheckSegments(int segments) {
  if (segments < 3) throw InputError("segments: expected at least 3, got " + std::to_string(segments));
}

// Adds a face to a growing (3, capacity) index array; `count` is the number of faces written.
void PushFace(Eigen::Matrix3Xi& F, Eigen::Index& count, int a, int b, int c) {
  if (count == F.cols()) F.conservativeResize(3, 2 * F.cols() + 8);
  F.col(count++) << a, b, c;
}

}  // namespace

TriMesh MakeBox(const Vec3& size) {
  CheckPositive(size.x(), "box size x");
  CheckPositive(size.y(), "box size y");
  CheckPositive(size.z(), "box size z");
  const Vec3 h = 0.5 * size;
  TriMesh mesh;
  mesh.V.resize(3, 8);
  // Corner i has x = +h.x if bit 0 is set, y = +h.y if bit 1, z = +h.z if bit 2.
  for (int i = 0; i < 8; ++i) {
    mesh.V.col(i) << ((i & 1) ? h.x() : -h.x()), ((i & 2) ? h.y() : -h.y()), ((i & 4) ? h.z() : -h.z());
  }
  mesh.F.resize(3, 12);
  mesh.F << 0, 0, 4, 4, 0, 0, 2, 2, 0, 0, 1, 1,  //
      2, 3, 5, 7, 1, 5, 6, 7, 4, 6, 3, 7,        //
      3, 1, 7, 6, 5, 4, 7, 3, 6, 2, 7, 5;
  // Faces, two per side: -z (0 2 3)(0 3 1), +z (4 5 7)(4 7 6), -y (0 1 5)(0 5 4), +y (2 6 7)(2 7 3),
  // -x (0 4 6)(0 6 2), +x (1 3 7)(1 7 5).
  return mesh;
}

Vec3 RevolvePoint(const Eigen::Vector2d& rz, int k, int segments) {
  const double theta = 2.0 * std::numbers::pi * (k % segments) / segments;
  return Vec3(rz.x() * std::cos(theta), rz.x() * std::sin(theta), rz.y());
}

TriMesh MakeRevolved(const std::vector<Eigen::Vector2d>& profile_rz, int segments) {
  CheckSegments(segments);
  // Drop consecutive duplicates (including last == first) so that no face is degenerate.
  std::vector<Eigen::Vector2d> profile;
  profile.reserve(profile_rz.size());
  for (const Eigen::Vector2d& p : profile_rz) {
    if (!p.allFinite() || p.x() < 0.0) {
      throw InputError("revolved profile: point (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) +
                       ") is not finite with r >= 0");
    }
    if (profile.empty() || p != profile.back()) profile.push_back(p);
  }
  while (profile.size() > 1 && profile.back() == profile.front()) profile.pop_back();
  const int n = static_cast<int>(profile.size());
  if (n < 3)
    throw InputError("revolved profile: expected at least 3 distinct points, got " + std::to_string(n));

  // Vertex layout: profile point i is a single pole vertex when r == 0, else a ring of `segments` vertices at
  // angles 2 pi k / segments about z. first[i] is the index of its first vertex.
  std::vector<int> first(n);
  int n_vertices = 0;
  for (int i = 0; i < n; ++i) {
    first[i] = n_vertices;
    n_vertices += profile[i].x() == 0.0 ? 1 : segments;
  }
  TriMesh mesh;
  mesh.V.resize(3, n_vertices);
  for (int i = 0; i < n; ++i) {
    if (profile[i].x() == 0.0) {
      mesh.V.col(first[i]) << 0.0, 0.0, profile[i].y();
      continue;
    }
    for (int k = 0; k < segments; ++k) mesh.V.col(first[i] + k) = RevolvePoint(profile[i], k, segments);
  }
  auto vertex = [&](int i, int k) { return profile[i].x() == 0.0 ? first[i] : first[i] + k % segments; };

  // For a counter-clockwise profile, the outward normal of the surface swept by edge i -> i+1 is
  // d/dtheta x d/ds, so the quad A=(i,k) B=(i,k+1) C=(i+1,k+1) D=(i+1,k) splits into (A,B,D) and (B,C,D).
  // A pole collapses A=B (keep B C D) or C=D (keep A B D); an edge along the axis sweeps nothing.
  mesh.F.resize(3, 2 * n * segments);
  Eigen::Index count = 0;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    const bool pole_i = profile[i].x() == 0.0, pole_j = profile[j].x() == 0.0;
    if (pole_i && pole_j) continue;
    for (int k = 0; k < segments; ++k) {
      const int a = vertex(i, k), b = vertex(i, k + 1), c = vertex(j, k + 1), d = vertex(j, k);
      if (!pole_i) PushFace(mesh.F, count, a, b, d);
      if (!pole_j) PushFace(mesh.F, count, b, c, d);
    }
  }
  mesh.F.conservativeResize(3, count);
  return mesh;
}

TriMesh MakeFrustum(double r_bottom, double r_top, double height, int segments) {
  CheckPositive(r_bottom, "frustum bottom radius");
  CheckPositive(height, "frustum height");
  if (!(r_top >= 0.0)) throw InputError("frustum top radius: expected >= 0, got " + std::to_string(r_top));
  // (0, height) repeats (r_top, height) for a cone; MakeRevolved drops the duplicate.
  return MakeRevolved({{0.0, 0.0}, {r_bottom, 0.0}, {r_top, height}, {0.0, height}}, segments);
}

TriMesh MakeCylinder(double radius, double height, int segments) {
  CheckPositive(radius, "cylinder radius");
  CheckPositive(height, "cylinder height");
  const double h = 0.5 * height;
  return MakeRevolved({{0.0, -h}, {radius, -h}, {radius, h}, {0.0, h}}, segments);
}

TriMesh MakeCone(double radius, double height, int segments) {
  return MakeFrustum(radius, 0.0, height, segments);
}

TriMesh MakeCapsule(double radius, double length, int segments) {
  CheckPositive(radius, "capsule radius");
  if (!(length >= 0.0)) throw InputError("capsule length: expected >= 0, got " + std::to_string(length));
  CheckSegments(segments);
  // Profile: bottom pole, quarter arc to the equator of the bottom cap at z = -L/2, quarter arc from the
  // top cap's equator at z = +L/2 to the top pole. With L == 0 the two equators coincide and are merged.
  const int n_arc = std::max(2, segments / 4);
  const double h = 0.5 * length;
  std::vector<Eigen::Vector2d> profile;
  profile.reserve(2 * n_arc + 2);
  for (int j = 0; j <= n_arc; ++j) {
    const double phi = -0.5 * std::numbers::pi + 0.5 * std::numbers::pi * j / n_arc;
    profile.emplace_back(j == 0 ? 0.0 : radius * std::cos(phi), -h + radius * std::sin(phi));
  }
  for (int j = 0; j <= n_arc; ++j) {
    const double phi = 0.5 * std::numbers::pi * j / n_arc;
    profile.emplace_back(j == n_arc ? 0.0 : radius * std::cos(phi), h + radius * std::sin(phi));
  }
  return MakeRevolved(profile, segments);
}

TriMesh MakeSphere(double radius, int subdivisions) {
  CheckPositive(radius, "sphere radius");
  if (subdivisions < 0 || subdivisions > 8) {
    throw InputError("sphere subdivisions: expected 0..8, got " + std::to_string(subdivisions));
  }
  // Unit icosahedron: vertices (0, +-1, +-t), (+-1, +-t, 0), (+-t, 0, +-1) with t the golden ratio.
  const double t = 0.5 * (1.0 + std::sqrt(5.0));
  TriMesh mesh;
  mesh.V.resize(3, 12);
  mesh.V << -1, 1, -1, 1, 0, 0, 0, 0, t, t, -t, -t,  //
      t, t, -t, -t, -1, 1, -1, 1, 0, 0, 0, 0,        //
      0, 0, 0, 0, t, t, -t, -t, -1, 1, -1, 1;
  mesh.F.resize(3, 20);
  mesh.F << 0, 0, 0, 0, 0, 1, 5, 11, 10, 7, 3, 3, 3, 3, 3, 4, 2, 6, 8, 9,  //
      11, 5, 1, 7, 10, 5, 11, 10, 7, 1, 9, 4, 2, 6, 8, 9, 4, 2, 6, 8,      //
      5, 1, 7, 10, 11, 9, 4, 2, 6, 8, 4, 2, 6, 8, 9, 5, 11, 10, 7, 1;
  // Face orientation is fixed up rather than trusted to the table: outward means normal . centroid > 0.
  for (Eigen::Index f = 0; f < mesh.F.cols(); ++f) {
    const Vec3 a = mesh.V.col(mesh.F(0, f)), b = mesh.V.col(mesh.F(1, f)), c = mesh.V.col(mesh.F(2, f));
    if ((b - a).cross(c - a).dot(a + b + c) < 0.0) std::swap(mesh.F(1, f), mesh.F(2, f));
  }
  mesh.V.colwise().normalize();

  // Each subdivision splits every triangle into 4 through its edge midpoints, shared between the two
  // triangles of an edge (key: the edge's vertex pair), and projected onto the unit sphere.
  const Eigen::Index n_final_vertices = 10 * (Eigen::Index{1} << (2 * subdivisions)) + 2;
  mesh.V.conservativeResize(3, n_final_vertices);
  Eigen::Index n_vertices = 12;
  std::unordered_map<uint64_t, int> midpoint;
  for (int s = 0; s < subdivisions; ++s) {
    midpoint.clear();
    midpoint.reserve(static_cast<size_t>(mesh.F.cols()) * 3 / 2);
    auto middle = [&](int i, int j) {
      const uint64_t key =
          (static_cast<uint64_t>(std::min(i, j)) << 32) | static_cast<uint32_t>(std::max(i, j));
      auto [it, inserted] = midpoint.try_emplace(key, static_cast<int>(n_vertices));
      if (inserted) mesh.V.col(n_vertices++) = (mesh.V.col(i) + mesh.V.col(j)).normalized();
      return it->second;
    };
    Eigen::Matrix3Xi F(3, 4 * mesh.F.cols());
    for (Eigen::Index f = 0; f < mesh.F.cols(); ++f) {
      const int a = mesh.F(0, f), b = mesh.F(1, f), c = mesh.F(2, f);
      const int ab = middle(a, b), bc = middle(b, c), ca = middle(c, a);
      F.col(4 * f) << a, ab, ca;
      F.col(4 * f + 1) << b, bc, ab;
      F.col(4 * f + 2) << c, ca, bc;
      F.col(4 * f + 3) << ab, bc, ca;
    }
    mesh.F = std::move(F);
  }
  mesh.V *= radius;
  return mesh;
}

}  // namespace wts
