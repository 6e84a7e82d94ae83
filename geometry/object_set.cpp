// Object sets from mesh folders (see object_set.h): reading, the split, the roles, the fingerprint, and the
// export of procedural objects as a set. Meshes are read by CGAL's IO (geometry/mesh_io.h); no CGAL here.
#include "geometry/object_set.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <exception>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"
#include "core/parallel_for.h"
#include "core/rng.h"
#include "geometry/json_io.h"
#include "geometry/mesh_io.h"

namespace wts {
namespace fs = std::filesystem;

namespace {

constexpr uint64_t kPurposeFingerprint = 0x0B1EC75E7ull;
constexpr uint64_t kPurposeObjectContent = 0x0B1EC7F11Eull;
constexpr uint64_t kPurposeExport = 0x0E7907ull;

// Size limits of an object for the table scenes (m).
constexpr double kMinLargestSide = 0.02;
constexpr double kMinSide = 0.002;
constexpr double kMaxSide = 0.6;
// Role limits (footprint radius about O, height), m; see object_set.h.
constexpr double kTargetMaxRadius = 0.15, kContainerMaxRadius = 0.35, kObstacleMaxRadius = 0.12;
constexpr double kMaxHeight = 0.3;
constexpr double kStableMargin = 0.001;    // m: the centre of mass this far inside a face's edges
constexpr double kMinOpeningHalf = 0.045;  // m: centre to inner wall (the held 5 x 5 cm box and room)
constexpr double kMinOpeningDepth = 0.02;  // m: rim above the floor
constexpr int kHeightMapCells = 256;       // across the larger horizontal side
constexpr double kLevelStep = 0.005;       // m between the levels an open top is looked for at

// sim/content_hash.h's ContentHasher scheme (Mix64 chained over the values, sizes included), on core's
// Mix64: geometry/ sits below sim/. File bytes go in 8-byte little-endian words.
class Hasher {
 public:
  explicit Hasher(uint64_t tag) : h_(Mix64(tag)) {}
  void Add(uint64_t v) { h_ = Mix64(h_ ^ Mix64(v)); }
  void Add(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    Add(bits);
  }
  void Add(const std::string& s) {
    Add(static_cast<uint64_t>(s.size()));
    for (unsigned char c : s) Add(static_cast<uint64_t>(c));
  }
  void AddBytes(const std::string& bytes) {
    Add(static_cast<uint64_t>(bytes.size()));
    for (size_t i = 0; i < bytes.size(); i += 8) {
      uint64_t word = 0;
      for (size_t k = 0; k < 8 && i + k < bytes.size(); ++k)
        word |= static_cast<uint64_t>(static_cast<unsigned char>(bytes[i + k])) << (8 * k);
      Add(word);
    }
  }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_;
};

std::string Show(double v, int digits = 3) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

bool IsMeshFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".stl" || ext == ".obj" || ext == ".ply" || ext == ".off";
}

// The entries of a folder, sorted by name; hidden ones left out.
std::vector<fs::directory_entry> Entries(const fs::path& dir) {
  std::vector<fs::directory_entry> out;
  std::error_code ec;
  fs::directory_iterator it(dir, ec), end;
  if (ec) throw InputError(dir.string() + ": cannot list the folder: " + ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec) throw InputError(dir.string() + ": cannot list the folder: " + ec.message());
    const std::string name = it->path().filename().string();
    if (!name.empty() && name[0] != '.') out.push_back(*it);
  }
  std::sort(out.begin(), out.end(),
            [](const auto& a, const auto& b) { return a.path().filename() < b.path().filename(); });
  return out;
}

// ---- geometry of one object -----------------------------------------------------------------------------
TriMesh PartsVertices(const ObjectModel& model) {
  TriMesh all;
  for (const ConvexPart& part : model.parts) all.Append(part.hull);
  if (all.Empty()) all = model.mesh;
  return all;
}

// Volume and first moment of a closed mesh by the divergence theorem (tetrahedra from the origin).
void AddMoments(const TriMesh& mesh, double* volume, Vec3* first) {
  for (int f = 0; f < mesh.NumFaces(); ++f) {
    const Vec3 a = FaceVertex(mesh, f, 0), b = FaceVertex(mesh, f, 1), c = FaceVertex(mesh, f, 2);
    const double v = a.dot(b.cross(c)) / 6.0;
    *volume += v;
    *first += v * (a + b + c) / 4.0;
  }
}

// The flat facets of a convex hull: its triangles grouped by plane, a triangle joining a facet when its three
// vertices lie within 0.1 nm of the facet's plane (the plane of its largest triangle: the slivers a hull
// triangulation makes of a many-sided cap have imprecise normals, their vertices are exact). Facets in order
// of their largest triangle's area, ties by its sorted vertices.
struct Facet {
  Vec3 n;
  double d;
  std::vector<int> triangles;
};
std::vector<Facet> HullFacets(const TriMesh& hull) {
  struct Tri {
    int f;
    double area;
    std::array<int, 3> sorted;
  };
  std::vector<Tri> tris;
  for (int f = 0; f < hull.NumFaces(); ++f) {
    const Vec3 a = FaceVertex(hull, f, 0), b = FaceVertex(hull, f, 1), c = FaceVertex(hull, f, 2);
    std::array<int, 3> v{hull.F(0, f), hull.F(1, f), hull.F(2, f)};
    std::sort(v.begin(), v.end());
    tris.push_back({f, 0.5 * (b - a).cross(c - a).norm(), v});
  }
  std::sort(tris.begin(), tris.end(), [](const Tri& x, const Tri& y) {
    return x.area != y.area ? x.area > y.area : x.sorted < y.sorted;
  });
  std::vector<Facet> facets;
  for (const Tri& t : tris) {
    const Vec3 a = FaceVertex(hull, t.f, 0), b = FaceVertex(hull, t.f, 1), c = FaceVertex(hull, t.f, 2);
    auto on = [&](const Facet& g) {
      return std::abs(g.n.dot(a) - g.d) < 1e-10 && std::abs(g.n.dot(b) - g.d) < 1e-10 &&
             std::abs(g.n.dot(c) - g.d) < 1e-10;
    };
    auto same = std::find_if(facets.begin(), facets.end(), on);
    if (same != facets.end()) {
      same->triangles.push_back(t.f);
      continue;
    }
    const Vec3 cross = (b - a).cross(c - a);
    if (!(cross.norm() > 0)) continue;  // a degenerate triangle of no facet: no plane
    const Vec3 n = cross.normalized();
    facets.push_back(Facet{n, n.dot((a + b + c) / 3.0), {t.f}});
  }
  return facets;
}

// The faces of a convex hull as a function of its vertices alone. CGAL's convex_hull_3 splits a flat facet of
// several vertices (a cylinder's cap) into triangles one way or another depending on what ran before on the
// thread (ConvexHull sorts its vertices, not that choice): here each facet (its triangles grouped by plane)
// is fanned from its smallest vertex along its boundary, and the faces sorted, so that an object set, and
// every scene drawn from it, is the same whatever the threads that loaded it. A facet whose boundary is not
// one simple loop, or whose fan would hold a degenerate triangle (collinear boundary vertices), keeps its
// triangles.
TriMesh CanonicalHullFaces(const TriMesh& hull) {
  const std::vector<Facet> facets = HullFacets(hull);
  std::vector<std::array<int, 3>> faces;
  for (const Facet& facet : facets) {
    auto keep = [&] {
      for (int f : facet.triangles) faces.push_back({hull.F(0, f), hull.F(1, f), hull.F(2, f)});
    };
    if (facet.triangles.size() == 1) {
      keep();
      continue;
    }
    std::set<std::pair<int, int>> edges;
    for (int f : facet.triangles)
      for (int k = 0; k < 3; ++k) edges.insert({hull.F(k, f), hull.F((k + 1) % 3, f)});
    std::map<int, int> next;
    bool simple = true;
    for (const auto& [i, j] : edges)
      if (!edges.count({j, i})) simple = next.emplace(i, j).second && simple;
    std::vector<int> loop;
    if (simple && !next.empty()) {
      loop.push_back(next.begin()->first);  // the smallest vertex of the boundary
      while (loop.size() <= next.size()) {
        auto it = next.find(loop.back());
        if (it == next.end()) break;
        if (it->second == loop.front()) break;
        loop.push_back(it->second);
      }
      simple = loop.size() == next.size() && next.at(loop.back()) == loop.front();
    }
    std::vector<std::array<int, 3>> fan;
    for (size_t i = 1; simple && i + 1 < loop.size(); ++i) {
      const Vec3 a = hull.V.col(loop[0]), b = hull.V.col(loop[i]), c = hull.V.col(loop[i + 1]);
      const double scale = std::max((b - a).squaredNorm(), (c - a).squaredNorm());
      if (!((b - a).cross(c - a).norm() > 1e-9 * scale)) simple = false;
      fan.push_back({loop[0], loop[i], loop[i + 1]});
    }
    if (!simple) {
      keep();
      continue;
    }
    faces.insert(faces.end(), fan.begin(), fan.end());
  }
  for (auto& f : faces) std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
  std::sort(faces.begin(), faces.end());
  TriMesh out;
  out.V = hull.V;
  out.F.resize(3, static_cast<Eigen::Index>(faces.size()));
  for (size_t k = 0; k < faces.size(); ++k)
    out.F.col(static_cast<Eigen::Index>(k)) << faces[k][0], faces[k][1], faces[k][2];
  return out;
}

// Shifts the whole model by d (mesh, parts and their planes).
void Shift(ObjectModel* model, const Vec3& d) {
  model->mesh.V.colwise() += d;
  for (ConvexPart& part : model->parts) {
    TriMesh hull = std::move(part.hull);
    hull.V.colwise() += d;
    part = ConvexPart::FromHull(std::move(hull));
  }
}

// Downward first hits over the convex parts on a grid with one empty cell all round: -inf = nothing below.
struct HeightMap {
  double x0 = 0, y0 = 0, h = 0;
  int nx = 0, ny = 0;
  std::vector<double> z;
  double At(int i, int j) const { return z[static_cast<size_t>(j) * nx + i]; }
  Eigen::Vector2d Centre(int i, int j) const { return {x0 + (i + 0.5) * h, y0 + (j + 0.5) * h}; }
  bool Hit(int i, int j) const { return i >= 0 && j >= 0 && i < nx && j < ny && At(i, j) > -1e300; }
};

HeightMap PartsHeightMap(const ObjectModel& model) {
  Eigen::AlignedBox3d box;
  for (const ConvexPart& part : model.parts) box.extend(part.hull.Bounds());
  HeightMap m;
  const Vec3 size = box.sizes();
  m.h = std::max(std::max(size.x(), size.y()) / kHeightMapCells, 0.001);
  m.nx = static_cast<int>(std::ceil(size.x() / m.h)) + 2;
  m.ny = static_cast<int>(std::ceil(size.y() / m.h)) + 2;
  m.x0 = box.min().x() - m.h;
  m.y0 = box.min().y() - m.h;
  m.z.assign(static_cast<size_t>(m.nx) * m.ny, -std::numeric_limits<double>::infinity());
  auto cross2 = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
    return u.x() * v.y() - u.y() * v.x();
  };
  for (const ConvexPart& part : model.parts) {
    const TriMesh& t = part.hull;
    for (int f = 0; f < t.NumFaces(); ++f) {
      const Vec3 a = FaceVertex(t, f, 0), b = FaceVertex(t, f, 1), c = FaceVertex(t, f, 2);
      const Eigen::Vector2d a2 = a.head<2>(), b2 = b.head<2>(), c2 = c.head<2>();
      const double area = cross2(b2 - a2, c2 - a2);
      if (std::abs(area) < 1e-14) continue;  // vertical: seen edge-on from above
      const double lo_x = std::min({a2.x(), b2.x(), c2.x()}), hi_x = std::max({a2.x(), b2.x(), c2.x()});
      const double lo_y = std::min({a2.y(), b2.y(), c2.y()}), hi_y = std::max({a2.y(), b2.y(), c2.y()});
      const int i0 = std::max(0, static_cast<int>(std::ceil((lo_x - m.x0) / m.h - 0.5)));
      const int i1 = std::min(m.nx - 1, static_cast<int>(std::floor((hi_x - m.x0) / m.h - 0.5)));
      const int j0 = std::max(0, static_cast<int>(std::ceil((lo_y - m.y0) / m.h - 0.5)));
      const int j1 = std::min(m.ny - 1, static_cast<int>(std::floor((hi_y - m.y0) / m.h - 0.5)));
      for (int j = j0; j <= j1; ++j) {
        for (int i = i0; i <= i1; ++i) {
          const Eigen::Vector2d p = m.Centre(i, j);
          const double w0 = cross2(b2 - p, c2 - p) / area, w1 = cross2(c2 - p, a2 - p) / area;
          const double w2 = 1.0 - w0 - w1;
          if (w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9) continue;
          double& z = m.z[static_cast<size_t>(j) * m.nx + i];
          z = std::max(z, w0 * a.z() + w1 * b.z() + w2 * c.z());
        }
      }
    }
  }
  return m;
}

struct OpeningCandidate {
  ContainerOpening opening;
  Eigen::Vector2d centre{0, 0};
  double area = 0.0;
  double half = 0.0;   // centre to the nearest inner wall
  double depth = 0.0;  // rim above floor
};

// The opening of one enclosed region (cells labelled `label`), about its centroid.
std::optional<OpeningCandidate> RegionOpening(const HeightMap& m, const std::vector<int>& labels, int label,
                                              const std::vector<int>& cells) {
  Eigen::Vector2d c(0, 0);
  for (int k : cells) c += m.Centre(k % m.nx, k / m.nx);
  c /= static_cast<double>(cells.size());
  const int ci = static_cast<int>(std::floor((c.x() - m.x0) / m.h));
  const int cj = static_cast<int>(std::floor((c.y() - m.y0) / m.h));
  if (ci < 0 || cj < 0 || ci >= m.nx || cj >= m.ny || labels[static_cast<size_t>(cj) * m.nx + ci] != label)
    return std::nullopt;  // the centroid is outside the region (a ring, an L)
  auto inside = [&](int i, int j) { return labels[static_cast<size_t>(j) * m.nx + i] == label; };
  // Circle: to the nearest cell centre outside the region, less a cell.
  double d_out = std::numeric_limits<double>::infinity();
  for (int j = 0; j < m.ny; ++j)
    for (int i = 0; i < m.nx; ++i)
      if (!inside(i, j)) d_out = std::min(d_out, (m.Centre(i, j) - c).norm());
  const double r = d_out - m.h;
  // Axis-aligned rectangle about c: for each half width kx cells, the largest half height (two pointers;
  // prefix sums of the cells outside the region).
  std::vector<int> prefix(static_cast<size_t>(m.nx + 1) * (m.ny + 1), 0);
  auto P = [&](int i, int j) -> int& { return prefix[static_cast<size_t>(j) * (m.nx + 1) + i]; };
  for (int j = 0; j < m.ny; ++j)
    for (int i = 0; i < m.nx; ++i)
      P(i + 1, j + 1) = P(i, j + 1) + P(i + 1, j) - P(i, j) + (inside(i, j) ? 0 : 1);
  auto free_rect = [&](double hx, double hy) {
    const int i0 = static_cast<int>(std::ceil((c.x() - hx - m.x0) / m.h - 0.5));
    const int i1 = static_cast<int>(std::floor((c.x() + hx - m.x0) / m.h - 0.5));
    const int j0 = static_cast<int>(std::ceil((c.y() - hy - m.y0) / m.h - 0.5));
    const int j1 = static_cast<int>(std::floor((c.y() + hy - m.y0) / m.h - 0.5));
    if (i0 < 0 || j0 < 0 || i1 >= m.nx || j1 >= m.ny) return false;
    if (i1 < i0 || j1 < j0) return true;
    return P(i1 + 1, j1 + 1) - P(i0, j1 + 1) - P(i1 + 1, j0) + P(i0, j0) == 0;
  };
  double best_hx = 0, best_hy = 0, best_rect = 0;
  int ky = 1;
  while (free_rect(m.h, (ky + 1) * m.h)) ++ky;
  for (int kx = 1; free_rect(kx * m.h, m.h); ++kx) {
    while (ky > 1 && !free_rect(kx * m.h, ky * m.h)) --ky;
    const double hx = (kx - 1) * m.h, hy = (ky - 1) * m.h;  // less a cell, as the circle
    if (4.0 * hx * hy > best_rect) {
      best_rect = 4.0 * hx * hy;
      best_hx = hx;
      best_hy = hy;
    }
  }
  OpeningCandidate o;
  o.centre = c;
  const bool round = r > 0 && std::numbers::pi * r * r >= best_rect;
  o.opening.round = round;
  o.opening.half_extents = round ? Eigen::Vector2d(r, r) : Eigen::Vector2d(best_hx, best_hy);
  o.area = round ? std::numbers::pi * r * r : best_rect;
  o.half = o.opening.half_extents.minCoeff();
  if (!(o.half > 0)) return std::nullopt;
  // Floor: the lowest point inside the opening. Rim: the lowest wall top around it (rays from the centre,
  // the highest point each crosses before the outside).
  double floor_z = m.At(ci, cj);
  for (int k : cells) {
    const Eigen::Vector2d p = m.Centre(k % m.nx, k / m.nx) - c;
    const bool in = round ? p.norm() <= r : std::abs(p.x()) <= best_hx && std::abs(p.y()) <= best_hy;
    if (in) floor_z = std::min(floor_z, m.z[static_cast<size_t>(k)]);
  }
  double rim = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 64; ++a) {
    const double phi = 2.0 * std::numbers::pi * a / 64;
    const Eigen::Vector2d dir(std::cos(phi), std::sin(phi));
    double top = -std::numeric_limits<double>::infinity();
    for (double s = 0.0;; s += 0.5 * m.h) {
      const Eigen::Vector2d p = c + s * dir;
      const int i = static_cast<int>(std::floor((p.x() - m.x0) / m.h));
      const int j = static_cast<int>(std::floor((p.y() - m.y0) / m.h));
      if (!m.Hit(i, j)) break;
      top = std::max(top, m.At(i, j));
    }
    rim = std::min(rim, top);
  }
  o.opening.rim_height = rim;
  o.opening.floor_height = floor_z;
  o.depth = rim - floor_z;
  return o;
}

}  // namespace

// ---- names
// --------------------------------------------------------------------------------------------------
const char* ToString(ObjectRole role) {
  switch (role) {
    case ObjectRole::Any:
      return "any";
    case ObjectRole::Target:
      return "target";
    case ObjectRole::Obstacle:
      return "obstacle";
    case ObjectRole::Container:
      return "container";
  }
  return "?";
}

const char* ToString(ObjectSplit split) {
  switch (split) {
    case ObjectSplit::All:
      return "all";
    case ObjectSplit::Train:
      return "train";
    case ObjectSplit::Eval:
      return "eval";
  }
  return "?";
}

ObjectSplit ParseObjectSplit(const std::string& name) {
  if (name == "all") return ObjectSplit::All;
  if (name == "train") return ObjectSplit::Train;
  if (name == "eval") return ObjectSplit::Eval;
  throw InputError("split '" + name + "': expected train, eval or all");
}

bool HeldOutForEvaluation(const std::string& name) {
  uint64_t h = 14695981039346656037ull;  // FNV-1a, 64 bit
  for (unsigned char c : name) h = (h ^ c) * 1099511628211ull;
  return h % 5 == 0;
}

std::string ObjectSet::FingerprintHex() const {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fingerprint));
  return buf;
}

// ---- analysis
// -----------------------------------------------------------------------------------------------
Vec3 CentreOfMass(const ObjectModel& model, bool mesh_closed) {
  double volume = 0.0;
  Vec3 first = Vec3::Zero();
  if (mesh_closed) {
    AddMoments(model.mesh, &volume, &first);
  } else {
    for (const ConvexPart& part : model.parts) AddMoments(part.hull, &volume, &first);
  }
  if (!(volume > 1e-15) || !first.allFinite()) return model.mesh.Bounds().center();
  return first / volume;
}

RestingPoses FindRestingPoses(const ObjectModel& model, const Vec3& com) {
  const TriMesh hull = CanonicalHullFaces(ConvexHull(PartsVertices(model).V));
  const std::vector<Facet> faces = HullFacets(hull);
  RestingPoses poses;
  poses.faces = static_cast<int>(faces.size());
  poses.upright_margin = -std::numeric_limits<double>::infinity();
  for (const Facet& face : faces) {
    // Boundary edges: those whose reverse is not in the face. The centre of mass projected on the face's
    // plane is inside when it is left of every edge (counter-clockwise seen from outside).
    std::set<std::pair<int, int>> edges;
    for (int f : face.triangles)
      for (int k = 0; k < 3; ++k) edges.insert({hull.F(k, f), hull.F((k + 1) % 3, f)});
    const Vec3 p = com - (face.n.dot(com) - face.d) * face.n;
    double margin = std::numeric_limits<double>::infinity();
    for (const auto& [i, j] : edges) {
      if (edges.count({j, i})) continue;
      const Vec3 a = hull.V.col(i), b = hull.V.col(j);
      const double length = (b - a).norm();
      if (!(length > 0)) continue;
      margin = std::min(margin, (b - a).cross(p - a).dot(face.n) / length);
    }
    if (!std::isfinite(margin)) continue;
    if (margin >= kStableMargin) ++poses.stable;
    if (margin > poses.best_margin) {
      poses.best_margin = margin;
      poses.best_normal = face.n;
    }
    const bool base = face.n.z() < -1.0 + 1e-6 && std::abs(face.d) < 1e-6;  // the face at z = 0
    if (base) {
      poses.upright_margin = margin;
      poses.upright = margin >= kStableMargin;
    }
  }
  return poses;
}

double MinHorizontalWidth(const ObjectModel& model) {
  const TriMesh all = PartsVertices(model);
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 180; ++i) {
    const Eigen::Vector2d dir(std::cos(std::numbers::pi * i / 180), std::sin(std::numbers::pi * i / 180));
    const Eigen::VectorXd s = all.V.topRows<2>().transpose() * dir;
    best = std::min(best, s.maxCoeff() - s.minCoeff());
  }
  return best;
}

std::optional<ContainerOpening> FindContainerOpening(const ObjectModel& model, Eigen::Vector2d* centre_O,
                                                     std::string* why) {
  const HeightMap m = PartsHeightMap(model);
  double z_top = -std::numeric_limits<double>::infinity(), z_low = std::numeric_limits<double>::infinity();
  for (double z : m.z)
    if (z > -1e300) {
      z_top = std::max(z_top, z);
      z_low = std::min(z_low, z);
    }
  std::optional<OpeningCandidate> best_seen;  // the best region found, usable or not (for *why)
  const int n = m.nx * m.ny;
  std::vector<int> labels(static_cast<size_t>(n));
  // From the top down: the first level with a usable enclosed region gives the widest opening.
  for (double level = z_top - kLevelStep; level >= z_low + kMinOpeningDepth; level -= kLevelStep) {
    // Regions: 4-connected cells below the level; enclosed when no 8-neighbour has nothing below it.
    std::fill(labels.begin(), labels.end(), -1);
    std::optional<OpeningCandidate> best;
    int next_label = 0;
    for (int start = 0; start < n; ++start) {
      if (labels[static_cast<size_t>(start)] != -1 || !(m.z[static_cast<size_t>(start)] > -1e300) ||
          !(m.z[static_cast<size_t>(start)] < level))
        continue;
      const int label = next_label++;
      std::vector<int> cells;
      bool enclosed = true;
      std::deque<int> queue{start};
      labels[static_cast<size_t>(start)] = label;
      while (!queue.empty()) {
        const int k = queue.front();
        queue.pop_front();
        cells.push_back(k);
        const int i = k % m.nx, j = k / m.nx;
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            if (!di && !dj) continue;
            const int a = i + di, b = j + dj;
            if (!m.Hit(a, b)) {
              enclosed = false;
              continue;
            }
            const int q = b * m.nx + a;
            if ((di && dj) || labels[static_cast<size_t>(q)] != -1 || !(m.z[static_cast<size_t>(q)] < level))
              continue;
            labels[static_cast<size_t>(q)] = label;
            queue.push_back(q);
          }
      }
      // Too small to hold the opening's circle: not worth the search.
      const double min_cells = std::numbers::pi * std::pow(kMinOpeningHalf / m.h, 2);
      if (!enclosed || static_cast<double>(cells.size()) < 0.5 * min_cells) continue;
      std::optional<OpeningCandidate> o = RegionOpening(m, labels, label, cells);
      if (!o) continue;
      if (!best_seen || o->area > best_seen->area) best_seen = o;
      if (o->half >= kMinOpeningHalf && o->depth >= kMinOpeningDepth && (!best || o->area > best->area))
        best = o;
    }
    if (best) {
      *centre_O = best->centre;
      if (why) why->clear();
      return best->opening;
    }
  }
  if (why) {
    if (!best_seen) {
      *why = "no open top over its convex parts (those of a hollow object come in a sub-folder)";
    } else if (best_seen->half < kMinOpeningHalf) {
      *why = "opening " + Show(100 * best_seen->half, 2) + " cm from centre to wall (< " +
             Show(100 * kMinOpeningHalf, 2) + ")";
    } else {
      *why = "opening " + Show(100 * best_seen->depth, 2) + " cm deep (< " + Show(100 * kMinOpeningDepth, 2) +
             ")";
    }
  }
  return std::nullopt;
}

// ---- loading
// ------------------------------------------------------------------------------------------------
namespace {

struct Source {
  std::string name;
  std::vector<std::string> files;  // relative to the set's folder: the mesh (if any) first
  bool has_mesh = false;           // files[0] is the mesh (else the parts make it)
  double scale = 1.0;
  ObjectRole role = ObjectRole::Any;
  bool eval = false;
};

Source DescribeEntry(const fs::path& dir, const fs::directory_entry& entry) {
  Source s;
  s.name = entry.path().filename().string();
  std::error_code ec;
  if (!entry.is_directory(ec)) {
    s.files.push_back(s.name);
    s.has_mesh = true;
    return s;
  }
  std::vector<std::string> meshes, parts;
  for (const fs::directory_entry& e : Entries(entry.path())) {
    if (e.is_directory(ec) || !IsMeshFile(e.path())) continue;
    const std::string rel = s.name + "/" + e.path().filename().string();
    (e.path().stem() == "mesh" ? meshes : parts).push_back(rel);
  }
  if (meshes.size() > 1)
    throw InputError((dir / s.name).string() + ": " + std::to_string(meshes.size()) + " mesh files (" +
                     meshes[0] + ", " + meshes[1] + "): expected at most one mesh.<ext>");
  if (meshes.empty() && parts.empty())
    throw InputError(
        (dir / s.name).string() +
        ": no mesh files (expected its convex parts as .stl, .obj, .ply or .off, and an optional "
        "mesh.<ext>)");
  s.has_mesh = !meshes.empty();
  s.files = meshes;
  s.files.insert(s.files.end(), parts.begin(), parts.end());
  return s;
}

ObjectRole ParseRole(const std::string& name, const JsonReader& r, const std::string& path) {
  for (ObjectRole role : {ObjectRole::Any, ObjectRole::Target, ObjectRole::Obstacle, ObjectRole::Container})
    if (name == ToString(role)) return role;
  r.Fail(path, "'" + name + "': expected any, target, obstacle or container");
}

double ParseScale(const Json& j, const JsonReader& r, const std::string& path) {
  const double s = r.Number(j, path);
  if (!(s > 0.0 && s <= 1000.0)) r.Fail(path, Show(s) + ": expected a scale in (0, 1000]");
  return s;
}

// objects.json: {"scale": S, "objects": {"<name>": {"scale": S, "role": R}}}; every name must be an object.
void ReadObjectsJson(const fs::path& file, std::vector<Source>* sources) {
  const JsonReader r{file.string()};
  Json doc;
  try {
    doc = Json::parse(ReadFile(file));
  } catch (const Json::exception& e) {
    std::string what = e.what();
    std::replace(what.begin(), what.end(), '\n', ' ');
    throw InputError(file.string() + ": not valid JSON: " + what);
  }
  if (!doc.is_object()) r.Fail("(top level)", "expected an object {\"scale\": ..., \"objects\": {...}}");
  double scale = 1.0;
  for (const auto& [key, value] : doc.items()) {
    if (key == "scale") {
      scale = ParseScale(value, r, "scale");
    } else if (key != "objects") {
      r.Fail(key, "unknown field (expected scale, objects)");
    }
  }
  for (Source& s : *sources) s.scale = scale;
  if (!doc.contains("objects")) return;
  const Json& objects = doc["objects"];
  if (!objects.is_object())
    r.Fail("objects", "expected an object {\"<name>\": {\"scale\": ..., \"role\": ...}}");
  for (const auto& [name, value] : objects.items()) {
    const std::string path = "objects." + name;
    const std::string& wanted = name;  // a structured binding cannot be captured before C++20 in clang 14
    auto it =
        std::find_if(sources->begin(), sources->end(), [&](const Source& s) { return s.name == wanted; });
    if (it == sources->end()) r.Fail(path, "no such object in " + file.parent_path().string());
    if (!value.is_object()) r.Fail(path, "expected an object {\"scale\": ..., \"role\": ...}");
    for (const auto& [key, v] : value.items()) {
      if (key == "scale") {
        it->scale = ParseScale(v, r, path + ".scale");
      } else if (key == "role") {
        it->role = ParseRole(r.String(v, path + ".role"), r, path + ".role");
      } else {
        r.Fail(path + "." + key, "unknown field (expected scale, role)");
      }
    }
  }
}

// The names of a list file, one per line ('#' comments, blank lines and surrounding blanks ignored).
std::vector<std::string> ReadList(const fs::path& file, const std::vector<Source>& sources) {
  std::vector<std::string> names;
  std::istringstream in(ReadFile(file));
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    const size_t b = line.find_first_not_of(" \t\r"), e = line.find_last_not_of(" \t\r");
    if (b == std::string::npos) continue;
    line = line.substr(b, e - b + 1);
    if (std::none_of(sources.begin(), sources.end(), [&](const Source& s) { return s.name == line; }))
      throw InputError(file.string() + ": line " + std::to_string(number) + ": '" + line +
                       "': no such object in " + file.parent_path().string());
    names.push_back(line);
  }
  return names;
}

void ApplySplit(const fs::path& dir, std::vector<Source>* sources) {
  const fs::path train_file = dir / "train.txt", eval_file = dir / "eval.txt";
  std::error_code ec;
  const bool has_train = fs::exists(train_file, ec), has_eval = fs::exists(eval_file, ec);
  if (!has_train && !has_eval) {
    for (Source& s : *sources) s.eval = HeldOutForEvaluation(s.name);
    return;
  }
  const std::vector<std::string> train =
      has_train ? ReadList(train_file, *sources) : std::vector<std::string>{};
  const std::vector<std::string> eval = has_eval ? ReadList(eval_file, *sources) : std::vector<std::string>{};
  auto listed = [](const std::vector<std::string>& list, const std::string& name) {
    return std::find(list.begin(), list.end(), name) != list.end();
  };
  for (Source& s : *sources) {
    const bool in_train = listed(train, s.name), in_eval = listed(eval, s.name);
    if (in_train && in_eval)
      throw InputError(eval_file.string() + ": '" + s.name +
                       "' is in train.txt too: an object is in one split");
    if (has_train && has_eval && !in_train && !in_eval)
      throw InputError(dir.string() + ": '" + s.name + "' is in neither train.txt nor eval.txt");
    s.eval = has_eval ? in_eval : !in_train;
  }
}

TriMesh ReadScaled(const fs::path& file, double scale) {
  TriMesh mesh = ReadMesh(file);
  mesh.V *= scale;
  return mesh;
}

void CheckSize(const TriMesh& mesh, const fs::path& file, double scale) {
  const Vec3 size = mesh.Bounds().sizes();
  const std::string dims =
      Show(size.x()) + " x " + Show(size.y()) + " x " + Show(size.z()) + " m (scale " + Show(scale, 6) + ")";
  const std::string units = ": wrong units? (objects.json \"scale\", --objects-scale)";
  if (size.maxCoeff() < kMinLargestSide)
    throw InputError(file.string() + ": " + dims + ": too small for the table scenes (largest side < " +
                     Show(kMinLargestSide) + " m)" + units);
  if (size.minCoeff() < kMinSide)
    throw InputError(file.string() + ": " + dims + ": too thin for the table scenes (a side < " +
                     Show(kMinSide) + " m)");
  if (size.maxCoeff() > kMaxSide)
    throw InputError(file.string() + ": " + dims + ": too large for the table scenes (a side > " +
                     Show(kMaxSide) + " m)" + units);
}

bool Allows(ObjectRole declared, ObjectRole role) {
  return declared == ObjectRole::Any || declared == role;
}

ObjectSetEntry LoadEntry(const fs::path& dir, const Source& s, const ObjectSetOptions& options) {
  ObjectSetEntry e;
  e.name = s.name;
  e.files = s.files;
  e.scale = s.scale * options.scale;
  e.role = s.role;
  e.eval = s.eval;
  Hasher content(kPurposeObjectContent);
  content.Add(static_cast<uint64_t>(s.files.size()));
  for (const std::string& f : s.files) {
    content.Add(f);
    content.AddBytes(ReadFile(dir / f));
  }
  e.content = content.value();

  // The mesh and the parts, scaled; the mesh's size checked before anything is built from it.
  TriMesh mesh;
  std::vector<TriMesh> parts;
  for (size_t k = 0; k < s.files.size(); ++k) {
    TriMesh m = ReadScaled(dir / s.files[k], e.scale);
    if (k == 0 && s.has_mesh)
      mesh = std::move(m);
    else
      parts.push_back(std::move(m));
  }
  if (!s.has_mesh)
    for (const TriMesh& part : parts) mesh.Append(part);
  const fs::path where = dir / (s.has_mesh ? s.files[0] : s.name);
  CheckSize(mesh, where, e.scale);
  auto build = [&] {
    e.model = ObjectFromMesh(mesh, parts);
    e.model.kind = ObjectKind::Mesh;
    for (ConvexPart& part : e.model.parts) part = ConvexPart::FromHull(CanonicalHullFaces(part.hull));
  };
  try {
    build();
    // Not stable on its lowest face: turned onto the face it rests on most stably, if it has one.
    const RestingPoses first =
        FindRestingPoses(e.model, CentreOfMass(e.model, InspectMesh(e.model.mesh).outward));
    if (!first.upright && first.best_margin >= kStableMargin) {
      const Isometry3 X =
          MakePose(Vec3::Zero(),
                   Eigen::Quaterniond::FromTwoVectors(first.best_normal, -Vec3::UnitZ()).toRotationMatrix());
      mesh = mesh.Transformed(X);
      for (TriMesh& part : parts) part = part.Transformed(X);
      build();
      e.reposed = true;
    }
  } catch (const InputError& error) {
    throw InputError(where.string() + ": " + error.what());
  }
  const MeshReport report = InspectMesh(e.model.mesh);
  e.closed = report.closed;
  if (report.closed) {
    e.volume = std::abs(report.volume);
  } else {
    for (const ConvexPart& part : e.model.parts) e.volume += std::abs(SignedVolume(part.hull));
  }

  // A container is centred on its opening (the place oracle and skill aim at O).
  std::string container_why;
  Eigen::Vector2d centre(0, 0);
  const std::optional<ContainerOpening> opening = FindContainerOpening(e.model, &centre, &container_why);
  if (opening) {
    Shift(&e.model, Vec3(-centre.x(), -centre.y(), 0.0));
    e.model.opening = opening;
  }
  e.com = CentreOfMass(e.model, report.closed && report.outward);
  e.resting = FindRestingPoses(e.model, e.com);
  e.min_width = MinHorizontalWidth(e.model);

  const double radius = FootprintRadius(e.model), height = ObjectHeight(e.model);
  if (e.reposed) e.notes.push_back("turned onto its most stable face (not stable on its lowest one)");
  if (!e.resting.upright) {
    e.notes.push_back(std::isfinite(e.resting.upright_margin)
                          ? "not stable upright (centre of mass " + Show(1000 * e.resting.upright_margin, 2) +
                                " mm from its base's edge)"
                          : "not stable upright (no flat base at its lowest point)");
  }
  const bool upright = e.resting.upright;
  auto note = [&](const std::string& role, const std::string& why) { e.notes.push_back(role + ": " + why); };
  auto too_big = [&](double max_radius) {
    return radius > max_radius   ? "radius " + Show(radius) + " m > " + Show(max_radius) + " m"
           : height > kMaxHeight ? "height " + Show(height) + " m > " + Show(kMaxHeight) + " m"
                                 : std::string();
  };
  if (Allows(e.role, ObjectRole::Target)) {
    const std::string big = too_big(kTargetMaxRadius);
    if (!big.empty()) {
      note("grasp target", big);
    } else if (e.min_width > options.max_grasp_width) {
      note("grasp target", "narrowest width " + Show(100 * e.min_width) + " cm > the stroke's " +
                               Show(100 * options.max_grasp_width) + " cm");
    } else if (upright) {
      if (options.grasp_check) e.antipodal_grasps = options.grasp_check(e.model, e.content);
      if (options.grasp_check && e.antipodal_grasps < options.min_grasps)
        note("grasp target", std::to_string(e.antipodal_grasps) + " antipodal grasps (< " +
                                 std::to_string(options.min_grasps) + ")");
      else
        e.grasp_target = true;
    }
  }
  if (Allows(e.role, ObjectRole::Container)) {
    const std::string big = too_big(kContainerMaxRadius);
    if (!opening) {
      // Most objects are not hollow: said only of a declared container, or of an open top too small.
      if (e.role == ObjectRole::Container || container_why.rfind("opening", 0) == 0)
        note("place target", container_why);
    } else if (!big.empty()) {
      note("place target", big);
    } else {
      e.place_target = upright;
    }
  }
  if (Allows(e.role, ObjectRole::Obstacle)) {
    const std::string big = too_big(kObstacleMaxRadius);
    if (!big.empty())
      note("obstacle", big);
    else
      e.obstacle = upright;
  }
  return e;
}

}  // namespace

ObjectSet LoadObjectSet(const fs::path& dir, const ObjectSetOptions& options) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InputError(dir.string() + ": no such folder");
  if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + ": not a folder");
  if (!(options.scale > 0.0 && options.scale <= 1000.0))
    throw InputError("object set scale " + Show(options.scale) + ": expected a scale in (0, 1000]");
  std::vector<Source> sources;
  for (const fs::directory_entry& entry : Entries(dir)) {
    const std::string name = entry.path().filename().string();
    if (name == "objects.json" || name == "train.txt" || name == "eval.txt") continue;
    if (!entry.is_directory(ec) && !IsMeshFile(entry.path())) continue;
    sources.push_back(DescribeEntry(dir, entry));
  }
  if (sources.empty())
    throw InputError(dir.string() +
                     ": no objects (expected one .stl, .obj, .ply or .off file, or one sub-folder of convex "
                     "parts, per object)");
  if (fs::exists(dir / "objects.json", ec)) ReadObjectsJson(dir / "objects.json", &sources);
  ApplySplit(dir, &sources);

  ObjectSet set;
  set.dir = dir.string();
  set.split = options.split;
  set.total = static_cast<int>(sources.size());
  std::vector<Source> used;
  for (const Source& s : sources)
    if (options.split == ObjectSplit::All || s.eval == (options.split == ObjectSplit::Eval))
      used.push_back(s);
  if (used.empty())
    throw InputError(dir.string() + ": no object in the " + ToString(options.split) + " split (of " +
                     std::to_string(sources.size()) + " objects)");

  // In parallel, the errors kept per object: the first in name order is reported, whatever the threads.
  set.objects.resize(used.size());
  std::vector<std::string> errors(used.size());
  ParallelFor(static_cast<int>(used.size()), ResolveThreads(options.threads), [&](int k, int) {
    try {
      set.objects[static_cast<size_t>(k)] = LoadEntry(dir, used[static_cast<size_t>(k)], options);
    } catch (const InputError& e) {
      errors[static_cast<size_t>(k)] = e.what();
    }
  });
  for (const std::string& error : errors)
    if (!error.empty()) throw InputError(error);

  Hasher fingerprint(kPurposeFingerprint);
  fingerprint.Add(std::string(ToString(options.split)));
  fingerprint.Add(static_cast<uint64_t>(set.objects.size()));
  for (size_t k = 0; k < set.objects.size(); ++k) {
    const ObjectSetEntry& e = set.objects[k];
    fingerprint.Add(e.name);
    fingerprint.Add(e.scale);
    fingerprint.Add(static_cast<uint64_t>(e.role));
    fingerprint.Add(e.content);
    if (e.grasp_target) set.grasp_targets.push_back(static_cast<int>(k));
    if (e.place_target) set.place_targets.push_back(static_cast<int>(k));
    if (e.obstacle) set.obstacles.push_back(static_cast<int>(k));
  }
  set.fingerprint = fingerprint.value();
  return set;
}

// ---- export
// -------------------------------------------------------------------------------------------------
std::vector<std::string> ExportProceduralObjects(const fs::path& dir, int count, uint64_t seed,
                                                 const std::string& extension) {
  if (count < 1 || count > 10000)
    throw InputError("export count " + std::to_string(count) + ": expected 1..10000");
  if (extension != ".off" && extension != ".stl")
    throw InputError("format '" + extension + "': expected .off or .stl");
  std::error_code ec;
  if (fs::exists(dir, ec) && !(fs::is_directory(dir, ec) && fs::is_empty(dir, ec)))
    throw InputError(dir.string() + ": exists and is not an empty folder: export writes a new set");
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw IoError(dir.string() + ": cannot create folder: " + ec.message());
  const int width = std::max(2, static_cast<int>(std::to_string(count - 1).size()));
  constexpr int kKinds = static_cast<int>(ObjectKind::Mesh);  // the procedural ones: Box .. Basket
  std::vector<std::string> names;
  for (int i = 0; i < count; ++i) {
    const ObjectKind kind = static_cast<ObjectKind>(i % kKinds);
    Rng rng({kPurposeExport, seed, static_cast<uint64_t>(i)});
    const ObjectModel model = MakeObject(kind, rng);
    std::string index = std::to_string(i);
    index.insert(0, static_cast<size_t>(width) - std::min(index.size(), static_cast<size_t>(width)), '0');
    const std::string stem = index + "_" + ToString(kind);
    if (model.parts.size() <= 1) {
      WriteMesh(model.mesh, dir / (stem + extension));
      names.push_back(stem + extension);
      continue;
    }
    fs::create_directories(dir / stem, ec);
    if (ec) throw IoError((dir / stem).string() + ": cannot create folder: " + ec.message());
    WriteMesh(model.mesh, dir / stem / ("mesh" + extension));
    for (size_t k = 0; k < model.parts.size(); ++k) {
      char part[32];
      std::snprintf(part, sizeof part, "part_%02zu", k);
      WriteMesh(model.parts[k].hull, dir / stem / (part + extension));
    }
    names.push_back(stem);
  }
  return names;
}

}  // namespace wts
