// Antipodal grasps of the true target (see antipodal_grasps.h).
#include "sim/antipodal_grasps.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "sim/oracle_collision.h"

namespace wts {
namespace {

// ---- rays and surface samples on the target mesh (frame O)
// --------------------------------------------------
Vec3 FaceNormal(const TriMesh& m, int f) {
  const Vec3 a = FaceVertex(m, f, 0);
  return (FaceVertex(m, f, 1) - a).cross(FaceVertex(m, f, 2) - a).normalized();
}

// Nearest hit (t > t_min) of the ray o + t d with the mesh (Moller-Trumbore, brute force); face index or -1.
int CastRay(const TriMesh& m, const Vec3& o, const Vec3& d, double t_min, double* t_hit) {
  int best = -1;
  double best_t = std::numeric_limits<double>::infinity();
  for (int f = 0; f < m.NumFaces(); ++f) {
    const Vec3 a = FaceVertex(m, f, 0);
    const Vec3 e1 = FaceVertex(m, f, 1) - a, e2 = FaceVertex(m, f, 2) - a;
    const Vec3 p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-14) continue;
    const double inv = 1.0 / det;
    const Vec3 s = o - a;
    const double u = s.dot(p) * inv;
    if (u < 0.0 || u > 1.0) continue;
    const Vec3 qv = s.cross(e1);
    const double v = d.dot(qv) * inv;
    if (v < 0.0 || u + v > 1.0) continue;
    const double t = e2.dot(qv) * inv;
    if (t > t_min && t < best_t) {
      best_t = t;
      best = f;
    }
  }
  *t_hit = best_t;
  return best;
}

struct Candidate {
  Grasp grasp;
  int order = 0;  // generation index: the tie-break that keeps the sort deterministic
};

// Unit vector perpendicular to `a`, as close to `preferred` as possible.
Vec3 PerpendicularTo(const Vec3& a, const Vec3& preferred) {
  Vec3 u = preferred - preferred.dot(a) * a;
  if (u.norm() < 1e-6) u = a.unitOrthogonal();
  return u.normalized();
}

// The horizontal direction into the structure the target rests in (its frame's +x: from the open front toward
// the back), or zero when the target does not rest in a structure.
Vec3 StructureInward(const Scene& scene) {
  const int s = scene.target_support.object;
  if (s < 0 || s >= static_cast<int>(scene.objects.size()) || scene.objects[s].role != Role::Structure)
    return Vec3::Zero();
  Vec3 x = scene.objects[s].X_WO.linear().col(0);
  x.z() = 0.0;
  return x.norm() > 1e-9 ? Vec3(x.normalized()) : Vec3::Zero();
}

// Preferred approach directions (W): top-down, horizontal away from the robot, and, for a target inside a
// structure, into the structure through its open front, horizontal and tilted down by each of
// GraspOracleOptions::structure_tilts_deg.
std::vector<Vec3> PreferredApproaches(const Vec3& toward_W, const Vec3& inward_W,
                                      const GraspOracleOptions& o) {
  std::vector<Vec3> out = {-Vec3::UnitZ(), toward_W};
  if (inward_W.squaredNorm() > 0.5) {
    for (const double tilt_deg : o.structure_tilts_deg) {
      const double a = tilt_deg * std::numbers::pi / 180.0;
      out.push_back((std::cos(a) * inward_W - std::sin(a) * Vec3::UnitZ()).normalized());
    }
  }
  return out;
}

double ApproachScore(const Vec3& z, const Vec3& toward_W, const Vec3& inward_W, double antipodal_cos,
                     const GraspOracleOptions& o) {
  return o.antipodal_weight * antipodal_cos + o.top_weight * (-z.z()) + o.side_weight * z.dot(toward_W) +
         o.inward_weight * z.dot(inward_W);
}

// Candidate tool frames for one antipodal pair (p, q in O, outward normals n1, n2; contact axis p -> q).
class CandidateBuilder {
 public:
  CandidateBuilder(const SceneObject& target, const Vec3& inward_W, double max_width,
                   const GraspOracleOptions& options)
      : target_(target),
        options_(options),
        max_width_(max_width),
        cos_cone_(std::cos(options.friction_cone_deg * std::numbers::pi / 180.0)),
        inward_(inward_W) {
    toward_ = target.X_WO.translation() - RobotBasePose().translation();
    toward_.z() = 0.0;
    toward_ = toward_.norm() > 1e-9 ? toward_.normalized() : Vec3::UnitX();
    preferred_ = PreferredApproaches(toward_, inward_, options);
  }
  const Vec3& toward_W() const { return toward_; }
  const std::vector<Vec3>& preferred_W() const { return preferred_; }

  void Add(const Vec3& p, const Vec3& q, const Vec3& n1, const Vec3& n2) {
    const double width = (q - p).norm();
    if (width < options_.min_width || width > max_width_) return;
    const Vec3 a = (q - p) / width;
    const double antipodal_cos = std::min(n1.dot(-a), n2.dot(a));
    if (antipodal_cos < cos_cone_) return;
    const Mat3& R_WO = target_.X_WO.linear();
    Grasp g;
    g.width = width;
    g.p_W_contact[0] = target_.X_WO * p;
    g.p_W_contact[1] = target_.X_WO * q;
    g.n_W_contact[0] = R_WO * n1;
    g.n_W_contact[1] = R_WO * n2;
    const Vec3 m_W = 0.5 * (g.p_W_contact[0] + g.p_W_contact[1]);
    const double cos_preferred = std::cos(options_.preferred_match_deg * std::numbers::pi / 180.0);
    // Both closing directions: the gripper is symmetric but its wrist camera (on +x_T) is not.
    for (const double sign : {1.0, -1.0}) {
      const Vec3 y = sign * (R_WO * a);
      const Vec3 u = PerpendicularTo(y, -Vec3::UnitZ());
      const Vec3 v = y.cross(u);
      std::vector<Vec3> approaches;
      for (int k = 0; k < options_.num_approach_angles; ++k) {
        const double theta = 2.0 * std::numbers::pi * k / options_.num_approach_angles;
        approaches.push_back(std::cos(theta) * u + std::sin(theta) * v);
      }
      // The approaches perpendicular to y nearest to the preferred ones (when within preferred_match_deg):
      // the evenly spaced ones above miss e.g. a 15-degree tilt into a drawer.
      for (const Vec3& d : preferred_) {
        const Vec3 z = d - d.dot(y) * y;
        if (z.norm() >= cos_preferred) approaches.push_back(z.normalized());
      }
      for (const Vec3& z : approaches) {
        Mat3 R;
        R.col(0) = y.cross(z);
        R.col(1) = y;
        R.col(2) = z;
        g.X_WT = MakePose(m_W, R);
        g.X_WT_pregrasp = g.X_WT * MakePose(Vec3(0, 0, -options_.pregrasp_distance));
        g.score = ApproachScore(z, toward_, inward_, antipodal_cos, options_) +
                  options_.camera_up_weight * R.col(0).z();
        out_.push_back({g, static_cast<int>(out_.size())});
      }
    }
  }

  std::vector<Candidate> Sorted() {
    std::sort(out_.begin(), out_.end(), [](const Candidate& l, const Candidate& r) {
      return l.grasp.score != r.grasp.score ? l.grasp.score > r.grasp.score : l.order < r.order;
    });
    return std::move(out_);
  }

 private:
  const SceneObject& target_;
  const GraspOracleOptions& options_;
  double max_width_, cos_cone_;
  Vec3 toward_, inward_;
  std::vector<Vec3> preferred_;
  std::vector<Candidate> out_;
};

// The last surface crossing of the line o + t d, t in [0, reach] (cast back from its far end): face and t.
// False if the line misses the mesh.
bool LastExit(const TriMesh& m, const Vec3& o, const Vec3& d, double reach, int* face, double* t) {
  const Vec3 far = o + reach * d;
  double back = 0.0;
  *face = CastRay(m, far, -d, 0.0, &back);
  *t = reach - back;
  return *face >= 0;
}

std::vector<Candidate> AntipodalCandidates(const SceneObject& target, const Vec3& inward_W, double max_width,
                                           const GraspOracleOptions& options, Rng& rng) {
  const TriMesh& mesh = target.model.mesh;
  CandidateBuilder builder(target, inward_W, max_width, options);
  const Eigen::AlignedBox3d bounds = mesh.Bounds();
  const double reach = bounds.diagonal().norm();
  // Surface samples, each with the opposite point along its inward normal (the first surface crossed: across
  // a wall of a hollow object) and, if different, the last one (across the whole object: the outside of a
  // mug or cup, closing over its cavity).
  const SurfaceSampler sampler(mesh);
  for (int i = 0; i < options.num_samples; ++i) {
    int face = -1;
    const Vec3 p = sampler.Sample(rng, &face);
    const Vec3 n1 = FaceNormal(mesh, face);
    double t = 0.0;
    const int f2 = CastRay(mesh, p, -n1, 1e-6, &t);
    if (f2 < 0) continue;
    builder.Add(p, p - t * n1, n1, FaceNormal(mesh, f2));
    int f3 = -1;
    double t3 = 0.0;
    if (options.outer_pairs && LastExit(mesh, p, -n1, 2.0 * reach, &f3, &t3) && t3 > t + 1e-4)
      builder.Add(p, p - t3 * n1, n1, FaceNormal(mesh, f3));
  }
  // Directed samples: lines whose closing axis is perpendicular to a preferred approach (in turn), entry and
  // exit points of the first solid segment they cross and, if different, the entry and the last exit.
  const Mat3 R_OW = target.X_WO.linear().transpose();
  std::vector<Vec3> preferred_O;
  for (const Vec3& d : builder.preferred_W()) preferred_O.push_back(R_OW * d);
  for (int i = 0; i < options.num_directed_samples; ++i) {
    const Vec3& d = preferred_O[i % preferred_O.size()];
    const Vec3 e1 = d.unitOrthogonal(), e2 = d.cross(e1);
    const double phi = rng.Uniform() * std::numbers::pi;
    const Vec3 y = std::cos(phi) * e1 + std::sin(phi) * e2;  // closing axis, perpendicular to d
    const Vec3 w = y.cross(d);                               // the third axis
    // The w offset, then the d offset: sequenced, in the order GCC evaluated the sum's operands
    // (unspecified).
    const double along_w = rng.Uniform(-1, 1);
    const double along_d = rng.Uniform(-1, 1);
    const Vec3 centre = bounds.center() + 0.5 * reach * (along_d * d + along_w * w);
    const Vec3 o = centre - reach * y;
    double t1 = 0.0, t2 = 0.0;
    const int f1 = CastRay(mesh, o, y, 0.0, &t1);
    if (f1 < 0) continue;
    const int f2 = CastRay(mesh, o, y, t1 + 1e-6, &t2);
    if (f2 < 0) continue;
    builder.Add(o + t1 * y, o + t2 * y, FaceNormal(mesh, f1), FaceNormal(mesh, f2));
    int f3 = -1;
    double t3 = 0.0;
    if (options.outer_pairs && LastExit(mesh, o, y, 2.0 * reach, &f3, &t3) && t3 > t2 + 1e-4)
      builder.Add(o + t1 * y, o + t3 * y, FaceNormal(mesh, f1), FaceNormal(mesh, f3));
  }
  return builder.Sorted();
}

bool NearDuplicate(const Grasp& g, const std::vector<Grasp>& kept, const GraspOracleOptions& o) {
  const double cos_angle = std::cos(o.dedup_angle_deg * std::numbers::pi / 180.0);
  for (const Grasp& k : kept) {
    if ((k.X_WT.translation() - g.X_WT.translation()).norm() < o.dedup_distance &&
        k.X_WT.linear().col(2).dot(g.X_WT.linear().col(2)) > cos_angle)
      return true;
  }
  return false;
}

void CheckOptions(const GraspOracleOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("GraspOracleOptions: " + why);
}

}  // namespace

bool GraspOracleOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* msg) {
    if (why) *why = msg;
    return false;
  };
  if (num_samples < 0 || num_directed_samples < 0 || num_samples + num_directed_samples < 1)
    return fail("num_samples and num_directed_samples must be >= 0, their sum >= 1");
  if (num_approach_angles < 1) return fail("num_approach_angles must be >= 1");
  if (!(friction_cone_deg > 0 && friction_cone_deg < 90)) return fail("friction_cone_deg must be in (0, 90)");
  if (!(clearance >= 0) || !(min_width >= 0) || !(open_margin >= 0) || !(gripper_margin >= 0))
    return fail("clearance, min_width, open_margin and gripper_margin must be >= 0");
  if (!(pregrasp_distance >= 0) || !(short_pregrasp_distance >= 0))
    return fail("pregrasp_distance and short_pregrasp_distance must be >= 0");
  if (approach_checks < 1) return fail("approach_checks must be >= 1");
  if (max_grasps < 1) return fail("max_grasps must be >= 1");
  return true;
}

bool GripperInCollision(const Scene& scene, const RobotModel& model, const Isometry3& X_WT, double opening,
                        const GraspOracleOptions& options, std::string* object) {
  CheckOptions(options);
  oracle::FloatingGripper gripper(model, options);
  const oracle::WorldParts world(scene);
  const int hit = world.FirstHit(gripper.At(X_WT, opening));
  if (hit >= 0 && object) *object = scene.objects[hit].name;
  return hit >= 0;
}

std::vector<Grasp> FindAntipodalGrasps(const Scene& scene, int target_index, const RobotModel& model,
                                       const GraspOracleOptions& options, Rng& rng) {
  oracle::CheckTargetIndex(scene, target_index);
  CheckOptions(options);
  const double max_open = model.max_finger_opening();
  const double max_width = max_open - 2.0 * options.clearance;
  std::vector<Candidate> candidates =
      AntipodalCandidates(scene.objects[target_index], StructureInward(scene), max_width, options, rng);
  oracle::FloatingGripper gripper(model, options);
  const oracle::WorldParts world(scene);
  std::vector<Grasp> kept;
  std::vector<double> distances = {options.pregrasp_distance};
  if (options.short_pregrasp_distance > 0 && options.short_pregrasp_distance < options.pregrasp_distance)
    distances.push_back(options.short_pregrasp_distance);
  for (Candidate& c : candidates) {
    if (static_cast<int>(kept.size()) >= options.max_grasps) break;
    Grasp& g = c.grasp;
    if (NearDuplicate(g, kept, options)) continue;
    const double opening = std::min(g.width + options.open_margin, max_open);
    if (world.FirstHit(gripper.At(g.X_WT, opening)) >= 0) continue;
    for (const double distance : distances) {
      bool free = true;
      for (int k = 1; free && k <= options.approach_checks; ++k) {
        const double back = distance * k / options.approach_checks;
        free = world.FirstHit(gripper.At(g.X_WT * MakePose(Vec3(0, 0, -back)), opening)) < 0;
      }
      if (free) {
        g.X_WT_pregrasp = g.X_WT * MakePose(Vec3(0, 0, -distance));
        kept.push_back(g);
        break;
      }
    }
  }
  return kept;
}

}  // namespace wts
