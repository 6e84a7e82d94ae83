// Privileged grasp and place oracles (see grasp_oracle.h).
#include "sim/grasp_oracle.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <initializer_list>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include "geometry/error.h"
#include "geometry/fcl_shapes.h"
#include "geometry/shapes.h"

namespace wts {
namespace {

constexpr uint64_t kPurposeOracle = 0x0AC1E5u;

// ---- FCL helpers ------------------------------------------------------------------------------------------
bool AabbOverlap(const fcl::AABBd& a, const fcl::AABBd& b) { return a.overlap(b); }

bool Collide(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  return fcl::collide(&a, &b, request, result) > 0;
}

// Every convex part of every scene object as an FCL object in W.
struct WorldParts {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> parts;
  std::vector<int> owner;  // scene object index per part

  explicit WorldParts(const Scene& scene) {
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      const SceneObject& o = scene.objects[i];
      for (const ConvexPart& part : o.model.parts) {
        auto obj = std::make_unique<fcl::CollisionObjectd>(MakeFclConvex(part.hull), o.X_WO);
        obj->computeAABB();
        parts.push_back(std::move(obj));
        owner.push_back(static_cast<int>(i));
      }
    }
  }
  // First scene object (index) any of `movers` (AABBs computed) intersects, skipping `skip`; -1 if none.
  int FirstHit(const std::vector<std::unique_ptr<fcl::CollisionObjectd>>& movers, int skip = -1) const {
    for (const auto& m : movers) {
      for (size_t k = 0; k < parts.size(); ++k) {
        if (owner[k] == skip || !AabbOverlap(m->getAABB(), parts[k]->getAABB())) continue;
        if (Collide(*m, *parts[k])) return owner[k];
      }
    }
    return -1;
  }
};

// ---- the floating gripper ---------------------------------------------------------------------------------
// Links rigidly attached to the tool: the highest link reached from the tool link through fixed joints and
// all its descendants through fixed joints.
std::vector<int> GripperLinks(const RobotModel& model) {
  const auto& links = model.links();
  const auto& joints = model.joints();
  auto fixed_parent = [&](int link) {
    const int j = links[link].parent_joint;
    return (j >= 0 && joints[j].type == JointType::Fixed) ? joints[j].parent_link : -1;
  };
  int top = model.tool_link();
  while (fixed_parent(top) >= 0) top = fixed_parent(top);
  std::vector<int> out;
  for (int l = 0; l < static_cast<int>(links.size()); ++l) {
    int cur = l;
    while (cur != top && fixed_parent(cur) >= 0) cur = fixed_parent(cur);
    if (cur == top) out.push_back(l);
  }
  return out;
}

struct GripperShape {
  LinkShape shape;
  Isometry3 X_TS;        // at the model's current finger opening
  double outward = 0.0;  // finger shapes: sign of the tool-frame y they move along when opening; 0 = rigid
};

class FloatingGripper {
 public:
  FloatingGripper(const RobotModel& model, const GraspOracleOptions& options)
      : current_opening_(model.finger_opening()) {
    RobotData data(model);
    ForwardKinematics(model, &data, model.Home());
    const Isometry3 X_TW = ToolPose(model, data).inverse();
    for (int l : GripperLinks(model)) {
      const RobotLink& link = model.links()[l];
      const bool finger = std::find(options.finger_links.begin(), options.finger_links.end(), link.name) !=
                          options.finger_links.end();
      const Isometry3 X_TL = X_TW * data.X_WL[l];
      for (const LinkShape& s : link.shapes) {
        GripperShape g{s, X_TL * s.X_LS, 0.0};
        if (finger) g.outward = g.X_TS.translation().y() >= 0 ? 1.0 : -1.0;
        shapes_.push_back(g);
        objects_.push_back(
            std::make_unique<fcl::CollisionObjectd>(MakeFclShape(s, options.gripper_margin), Isometry3::Identity()));
      }
    }
  }
  // Places the shapes at X_WT with the pads `opening` apart.
  const std::vector<std::unique_ptr<fcl::CollisionObjectd>>& At(const Isometry3& X_WT, double opening) {
    for (size_t i = 0; i < shapes_.size(); ++i) {
      Isometry3 X_TS = shapes_[i].X_TS;
      X_TS.translation().y() -= shapes_[i].outward * 0.5 * (current_opening_ - opening);
      objects_[i]->setTransform(X_WT * X_TS);
      objects_[i]->computeAABB();
    }
    return objects_;
  }

 private:
  double current_opening_;
  std::vector<GripperShape> shapes_;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects_;
};

// ---- rays and surface samples on the target mesh (frame O) --------------------------------------------------
Vec3 FaceVertex(const TriMesh& m, int f, int k) { return m.V.col(m.F(k, f)); }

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

struct SurfaceSampler {
  const TriMesh& mesh;
  std::vector<double> cumulative;  // (n_faces) cumulative areas
  explicit SurfaceSampler(const TriMesh& m) : mesh(m) {
    double total = 0.0;
    for (int f = 0; f < m.NumFaces(); ++f) {
      const Vec3 a = FaceVertex(m, f, 0);
      total += 0.5 * (FaceVertex(m, f, 1) - a).cross(FaceVertex(m, f, 2) - a).norm();
      cumulative.push_back(total);
    }
  }
  // A point on face *face, area-weighted.
  Vec3 Sample(Rng& rng, int* face) const {
    const double r = rng.Uniform() * cumulative.back();
    const int f = static_cast<int>(std::upper_bound(cumulative.begin(), cumulative.end(), r) - cumulative.begin());
    *face = std::min(f, mesh.NumFaces() - 1);
    const double s = std::sqrt(rng.Uniform()), t = rng.Uniform();
    const Vec3 a = FaceVertex(mesh, *face, 0), b = FaceVertex(mesh, *face, 1), c = FaceVertex(mesh, *face, 2);
    return (1.0 - s) * a + s * (1.0 - t) * b + s * t * c;
  }
};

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
std::vector<Vec3> PreferredApproaches(const Vec3& toward_W, const Vec3& inward_W, const GraspOracleOptions& o) {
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
      : target_(target), options_(options), max_width_(max_width),
        cos_cone_(std::cos(options.friction_cone_deg * std::numbers::pi / 180.0)), inward_(inward_W) {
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
    const Vec3 y = std::cos(phi) * e1 + std::sin(phi) * e2;     // closing axis, perpendicular to d
    const Vec3 w = y.cross(d);                                   // the third axis
    const Vec3 centre = bounds.center() + 0.5 * reach * (rng.Uniform(-1, 1) * d + rng.Uniform(-1, 1) * w);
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

void CheckTargetIndex(const Scene& scene, int index) {
  if (index < 0 || index >= static_cast<int>(scene.objects.size()))
    throw InputError("grasp oracle: object index " + std::to_string(index) + " out of range (scene has " +
                     std::to_string(scene.objects.size()) + " objects)");
}

void CheckOptions(const GraspOracleOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("GraspOracleOptions: " + why);
}

// ---- arm helpers ------------------------------------------------------------------------------------------
std::string ContactReason(const Contact& c) {
  return std::string(c.self ? "self_collision:" : "arm_collision:") + c.link + ":" + c.object;
}

// Returns "" if q is acceptable, else why not.
using ConfigCheck = std::function<std::string(const Eigen::VectorXd& q)>;

// The posture seeds for a tool target at p_W: each of options.posture_seeds with its first joint turned by
// the azimuth of p_W about the base's z axis (those with the wrong size are skipped).
std::vector<Eigen::VectorXd> PostureSeeds(const RobotModel& model, const Vec3& p_W, const ArmOracleOptions& options) {
  std::vector<Eigen::VectorXd> out;
  const Vec3 p_B = model.X_WB.inverse() * p_W;
  const double azimuth = std::atan2(p_B.y(), p_B.x());
  for (const std::vector<double>& s : options.posture_seeds) {
    if (static_cast<int>(s.size()) != model.nq()) continue;
    Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(s.data(), model.nq());
    q[0] += azimuth;
    if (q[0] > model.upper()[0]) q[0] -= 2.0 * std::numbers::pi;
    if (q[0] < model.lower()[0]) q[0] += 2.0 * std::numbers::pi;
    out.push_back(q.cwiseMax(model.lower()).cwiseMin(model.upper()));
  }
  return out;
}

// IK for the tool at X_WT whose solution passes `check`: the first attempt from `seed`, then one from each
// posture seed (PostureSeeds), then ik_attempts - 1 more alternately from
// the home configuration perturbed and from uniform random configurations. On failure *reason is
// "ik_failed:<stage>" if no attempt converged, else the last check's.
bool SolveToolIk(const RobotModel& model, RobotData* data, const Isometry3& X_WT, const Eigen::VectorXd& seed,
                 const ArmOracleOptions& options, const ConfigCheck& check, const std::string& stage, Rng& rng,
                 Eigen::VectorXd* q, std::string* reason) {
  *reason = "ik_failed:" + stage;
  const auto attempt_from = [&](const Eigen::VectorXd& start) {
    const IkResult r = SolveIk(model, data, model.tool_link(), Isometry3::Identity(), X_WT, start, rng, options.ik);
    if (r.status != IkStatus::Converged || !model.WithinLimits(r.q)) return false;
    if (std::string why = check(r.q); !why.empty()) {
      *reason = std::move(why);
      return false;
    }
    *q = r.q;
    reason->clear();
    return true;
  };
  if (options.ik_attempts < 1) return false;
  if (attempt_from(seed)) return true;
  for (const Eigen::VectorXd& s : PostureSeeds(model, X_WT.translation(), options))
    if (attempt_from(s)) return true;
  Eigen::VectorXd start = seed;
  const Eigen::VectorXd home = model.Home();
  for (int attempt = 0; attempt + 1 < options.ik_attempts; ++attempt) {
    // Next seed: alternately home perturbed (growing with the attempt) and uniform within the limits.
    const double spread = options.seed_spread * (attempt / 2 + 1);
    for (int j = 0; j < model.nq(); ++j) {
      start[j] = attempt % 2 == 0
                     ? std::clamp(home[j] + spread * rng.Normal(), model.lower()[j], model.upper()[j])
                     : rng.Uniform(model.lower()[j], model.upper()[j]);
    }
    if (attempt_from(start)) return true;
  }
  return false;
}

// A collision reason for q against the colliders (first hit), or "" if free.
std::string CollisionReason(RobotData* data, const Eigen::VectorXd& q, std::initializer_list<RobotCollider*> colliders) {
  for (RobotCollider* c : colliders) {
    Contact contact;
    if (c->InCollision(data, q, &contact)) return ContactReason(contact);
  }
  return "";
}

struct LiftCandidate {
  Isometry3 X_WT;
  LiftKind kind;
};

// The lifts tried after closing, in order: straight up lift_height; straight up by lower heights (steps of
// lift_step down to min_lift_height) for a target under a drawer top or the next shelf board; then backing out
// along the reverse approach (horizontal part) by retreat_distance while rising min_lift_height.
std::vector<LiftCandidate> LiftCandidates(const Grasp& grasp, const ArmOracleOptions& o) {
  std::vector<LiftCandidate> out;
  out.push_back({MakePose(Vec3(0, 0, o.lift_height)) * grasp.X_WT, LiftKind::Up});
  if (o.min_lift_height > 0 && o.min_lift_height < o.lift_height) {
    if (o.lift_step > 0)
      for (double h = o.lift_height - o.lift_step; h > o.min_lift_height + 1e-9; h -= o.lift_step)
        out.push_back({MakePose(Vec3(0, 0, h)) * grasp.X_WT, LiftKind::ShortUp});
    out.push_back({MakePose(Vec3(0, 0, o.min_lift_height)) * grasp.X_WT, LiftKind::ShortUp});
  }
  if (o.retreat_distance > 0) {
    Vec3 back = -grasp.X_WT.linear().col(2);
    back.z() = 0.0;
    if (back.norm() > 0.2) {  // not for near-vertical approaches (the straight lift is the retreat)
      const Vec3 d = o.retreat_distance * back.normalized() + Vec3(0, 0, std::max(o.min_lift_height, 0.0));
      out.push_back({MakePose(d) * grasp.X_WT, LiftKind::Retreat});
    }
  }
  return out;
}

std::vector<std::string> LinkNames(const RobotModel& model, const std::vector<int>& links) {
  std::vector<std::string> names;
  for (int l : links) names.push_back(model.links()[l].name);
  return names;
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
  FloatingGripper gripper(model, options);
  const WorldParts world(scene);
  const int hit = world.FirstHit(gripper.At(X_WT, opening));
  if (hit >= 0 && object) *object = scene.objects[hit].name;
  return hit >= 0;
}

std::vector<Grasp> FindAntipodalGrasps(const Scene& scene, int target_index, const RobotModel& model,
                                       const GraspOracleOptions& options, Rng& rng) {
  CheckTargetIndex(scene, target_index);
  CheckOptions(options);
  const double max_open = model.max_finger_opening();
  const double max_width = max_open - 2.0 * options.clearance;
  std::vector<Candidate> candidates =
      AntipodalCandidates(scene.objects[target_index], StructureInward(scene), max_width, options, rng);
  FloatingGripper gripper(model, options);
  const WorldParts world(scene);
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

namespace {

// PlanGraspWithArm for the grasp's own pre-grasp pose.
ArmGraspPlan PlanGraspOnce(const Scene& scene, int target_index, const RobotModel& model,
                           const CollisionWorld& world, const Grasp& grasp, const ArmOracleOptions& options,
                           Rng& rng) {
  ArmGraspPlan plan;
  plan.grasp = grasp;
  const std::string& target_name = scene.objects[target_index].name;
  CollisionOptions all_options;
  all_options.margin = options.margin;
  RobotCollider all(model, world, all_options);
  CollisionOptions no_target_options = all_options;
  no_target_options.ignore_objects = {target_name};
  RobotCollider no_target(model, world, no_target_options);
  CollisionOptions arm_only_options = all_options;
  arm_only_options.ignore_links = LinkNames(model, GripperLinks(model));
  arm_only_options.self_collision = false;
  RobotCollider arm_only(model, world, arm_only_options);

  RobotData data(model);
  const ConfigCheck free_of_all = [&](const Eigen::VectorXd& q) { return CollisionReason(&data, q, {&all}); };
  const ConfigCheck free_holding = [&](const Eigen::VectorXd& q) {
    return CollisionReason(&data, q, {&no_target, &arm_only});
  };
  // Joint-space segment checks: interpolation_checks + 1 configurations from (excluding) q_from to q_to.
  const auto segment_free = [&](const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_to,
                                const ConfigCheck& check) {
    for (int k = 1; k <= options.interpolation_checks + 1; ++k) {
      const double s = static_cast<double>(k) / (options.interpolation_checks + 1);
      if (std::string r = check((1.0 - s) * q_from + s * q_to); !r.empty()) return r;
    }
    return std::string();
  };
  // A straight tool motion from q_from (at X_from) to X_to, orientation kept, in options.track_steps steps:
  // each step's IK from the previous step's solution, without restarts (the same IK branch), each joint-space
  // segment checked with `check`. Fills *path with the configurations (q_from first); false on failure.
  IkOptions local_ik = options.ik;
  local_ik.restarts = 0;
  const auto track = [&](const Eigen::VectorXd& q_from, const Isometry3& X_from, const Isometry3& X_to,
                         const ConfigCheck& check, std::vector<Eigen::VectorXd>* path, std::string* reason) {
    path->assign(1, q_from);
    const int steps = std::max(1, options.track_steps);
    for (int k = 1; k <= steps; ++k) {
      Isometry3 X = X_to;
      X.translation() = X_from.translation() + (X_to.translation() - X_from.translation()) * k / steps;
      const IkResult r = SolveIk(model, &data, model.tool_link(), Isometry3::Identity(), X, path->back(), rng, local_ik);
      if (r.status != IkStatus::Converged || !model.WithinLimits(r.q)) {
        *reason = "ik_failed:track";
        return false;
      }
      if (std::string why = segment_free(path->back(), r.q, check); !why.empty()) {
        *reason = std::move(why);
        return false;
      }
      path->push_back(r.q);
    }
    return true;
  };

  plan.stage = "pregrasp";
  if (!SolveToolIk(model, &data, grasp.X_WT_pregrasp, model.Home(), options, free_of_all, "pregrasp", rng,
                   &plan.q_pregrasp, &plan.reason))
    return plan;
  // The approach: tracked along the straight line; else any grasp configuration whose joint-space segment
  // from the pre-grasp one is free.
  plan.stage = "grasp";
  if (options.track_steps > 0 &&
      track(plan.q_pregrasp, grasp.X_WT_pregrasp, grasp.X_WT, free_holding, &plan.approach_path, &plan.reason)) {
    plan.q_grasp = plan.approach_path.back();
  } else {
    const ConfigCheck grasp_reached = [&](const Eigen::VectorXd& q) {
      return segment_free(plan.q_pregrasp, q, free_holding);
    };
    if (!SolveToolIk(model, &data, grasp.X_WT, plan.q_pregrasp, options, grasp_reached, "grasp", rng,
                     &plan.q_grasp, &plan.reason))
      return plan;
    plan.approach_path = {plan.q_pregrasp, plan.q_grasp};
  }

  // The lift, with the target carried rigidly by the tool: tried in LiftCandidates' order, each pre-checked
  // cheaply (the floating gripper and the carried target at the end pose), then tracked (else IK from the
  // grasp configuration), the arm checked along the joint-space segments, the carried target at the tool pose
  // of each checked configuration.
  plan.stage = "lift";
  const SceneObject& target = scene.objects[target_index];
  const Isometry3 X_TO = grasp.X_WT.inverse() * target.X_WO;
  const WorldParts parts(scene);
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> held;
  for (const ConvexPart& part : target.model.parts)
    held.push_back(std::make_unique<fcl::CollisionObjectd>(MakeFclConvex(part.hull), Isometry3::Identity()));
  const double z_grasp = grasp.X_WT.translation().z();
  // The carried target at tool pose X_WT: the first other object it intersects ("" if none). Skipped while
  // the tool has risen less than 5 mm (the target still touches its support).
  const auto held_hit = [&](const Isometry3& X_WT) -> std::string {
    if (!options.check_held || X_WT.translation().z() - z_grasp < 0.005) return "";
    for (auto& h : held) {
      h->setTransform(X_WT * X_TO);
      h->computeAABB();
    }
    const int hit = parts.FirstHit(held, target_index);
    return hit >= 0 ? "held_collision:" + scene.objects[hit].name : "";
  };
  const ConfigCheck carrying = [&](const Eigen::VectorXd& q) {
    if (std::string r = free_holding(q); !r.empty()) return r;
    ForwardKinematics(model, &data, q);
    return held_hit(ToolPose(model, data));
  };
  const ConfigCheck lifted = [&](const Eigen::VectorXd& q) { return segment_free(plan.q_grasp, q, carrying); };
  FloatingGripper gripper(model, GraspOracleOptions{});
  std::string first_reason;
  for (const LiftCandidate& c : LiftCandidates(grasp, options)) {
    std::string reason;
    bool ok = false;
    if (const int hit = parts.FirstHit(gripper.At(c.X_WT, grasp.width), target_index); hit >= 0) {
      reason = "gripper_collision:" + scene.objects[hit].name;
    } else if (std::string h = held_hit(c.X_WT); !h.empty()) {
      reason = std::move(h);
    } else if (options.track_steps > 0 && track(plan.q_grasp, grasp.X_WT, c.X_WT, carrying, &plan.lift_path, &reason)) {
      ok = true;
      plan.q_lift = plan.lift_path.back();
    } else if (SolveToolIk(model, &data, c.X_WT, plan.q_grasp, options, lifted, "lift", rng, &plan.q_lift,
                           &reason)) {
      ok = true;
      plan.lift_path = {plan.q_grasp, plan.q_lift};
    }
    if (ok) {
      plan.ok = true;
      plan.reason.clear();
      plan.stage.clear();
      plan.lift = c.kind;
      plan.X_WT_lift = c.X_WT;
      return plan;
    }
    if (first_reason.empty()) first_reason = reason;  // the full straight lift's failure
  }
  plan.lift_path.clear();
  plan.reason = first_reason.empty() ? "ik_failed:lift" : first_reason;
  return plan;
}

}  // namespace

ArmGraspPlan PlanGraspWithArm(const Scene& scene, int target_index, const RobotModel& model,
                              const CollisionWorld& world, const Grasp& grasp, const ArmOracleOptions& options,
                              Rng& rng) {
  CheckTargetIndex(scene, target_index);
  ArmGraspPlan first = PlanGraspOnce(scene, target_index, model, world, grasp, options, rng);
  const double distance = (grasp.X_WT.translation() - grasp.X_WT_pregrasp.translation()).norm();
  if (first.ok || first.stage == "lift" || !(options.short_pregrasp_distance > 0) ||
      options.short_pregrasp_distance >= distance - 1e-9)
    return first;
  // The pre-grasp pose or the approach failed with the arm: the shorter approach (a part of the one the
  // floating gripper was checked along).
  Grasp closer = grasp;
  closer.X_WT_pregrasp = grasp.X_WT * MakePose(Vec3(0, 0, -options.short_pregrasp_distance));
  ArmGraspPlan second = PlanGraspOnce(scene, target_index, model, world, closer, options, rng);
  return second.ok ? second : first;
}

ObjectModel DefaultHeldObject() { return ObjectFromMesh(MakeBox(Vec3(0.05, 0.05, 0.08))); }

namespace {
// Tool frame closing along y_H with approach z_T, `below_top` under the held object's top.
Isometry3 HoldPose(const ObjectModel& held, const Vec3& z_T, double below_top) {
  const Eigen::AlignedBox3d b = held.mesh.Bounds();
  Mat3 R;
  R.col(1) = Vec3::UnitY();
  R.col(2) = z_T;
  R.col(0) = R.col(1).cross(z_T);
  return MakePose(Vec3(b.center().x(), b.center().y(), b.max().z() - below_top), R);
}
}  // namespace

Isometry3 TopDownHoldPose(const ObjectModel& held) { return HoldPose(held, -Vec3::UnitZ(), 0.02); }
Isometry3 SideHoldPose(const ObjectModel& held) { return HoldPose(held, Vec3::UnitX(), 0.025); }

PlacePlan PlacePose(const Scene& scene, int container_index, const RobotModel& model, const CollisionWorld& world,
                    const PlaceOracleOptions& options, const ArmOracleOptions& arm_options, Rng& rng) {
  CheckTargetIndex(scene, container_index);
  PlacePlan plan;
  const SceneObject& container = scene.objects[container_index];
  if (!container.model.opening) {
    plan.reason = "not_a_container";
    return plan;
  }
  const ObjectModel held = options.held ? *options.held : DefaultHeldObject();
  const std::vector<Isometry3> holds =
      options.X_HT ? std::vector<Isometry3>{*options.X_HT} : std::vector<Isometry3>{TopDownHoldPose(held), SideHoldPose(held)};
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> held_parts;
  for (const ConvexPart& part : held.parts)
    held_parts.push_back(std::make_unique<fcl::CollisionObjectd>(MakeFclConvex(part.hull), Isometry3::Identity()));
  const WorldParts parts(scene);
  CollisionOptions collision;
  collision.margin = arm_options.margin;
  RobotCollider collider(model, world, collision);
  RobotData data(model);

  const Vec3 p_W_rim = container.X_WO * Vec3(0, 0, container.model.opening->rim_height);
  const Vec3 away = p_W_rim - RobotBasePose().translation();
  const double away_yaw = std::atan2(away.y(), away.x());
  const int num_yaws = std::max(1, options.num_yaws);
  plan.reason = "no_yaw_tried";
  for (int i = 0; i < num_yaws * static_cast<int>(holds.size()); ++i) {
    const Isometry3& X_HT = holds[i / num_yaws];
    const int k = i % num_yaws;  // 0, +1, -1, +2, -2, ... steps of 2 pi / num_yaws
    const int step = (k + 1) / 2 * (k % 2 == 1 ? 1 : -1);
    const double yaw = away_yaw + 2.0 * std::numbers::pi * step / num_yaws;
    const Isometry3 X_WH = YawPose(p_W_rim.x(), p_W_rim.y(), p_W_rim.z() + options.drop_height, yaw);
    for (auto& h : held_parts) {
      h->setTransform(X_WH);
      h->computeAABB();
    }
    if (const int hit = parts.FirstHit(held_parts); hit >= 0) {
      plan.reason = "held_collision:" + scene.objects[hit].name;
      continue;
    }
    const Isometry3 X_WT = X_WH * X_HT;
    Eigen::VectorXd q;
    const ConfigCheck free = [&](const Eigen::VectorXd& c) { return CollisionReason(&data, c, {&collider}); };
    if (!SolveToolIk(model, &data, X_WT, model.Home(), arm_options, free, "place", rng, &q, &plan.reason)) continue;
    plan.ok = true;
    plan.reason.clear();
    plan.X_WT = X_WT;
    plan.X_WH = X_WH;
    plan.q = q;
    return plan;
  }
  return plan;
}

OracleResult ValidateScene(const Scene& scene, const RobotModel& model, const ValidateOptions& options) {
  OracleResult result;
  const CollisionWorld world = CollisionWorld::FromScene(scene);
  Rng rng({scene.seed, options.seed, kPurposeOracle, static_cast<uint64_t>(scene.spec.task)});
  if (scene.spec.task == Task::Place) {
    result.place_plan = PlacePose(scene, scene.target, model, world, options.place, options.arm, rng);
    result.feasible = result.place_plan.ok;
    result.reason = result.place_plan.reason;
    return result;
  }
  const std::vector<Grasp> grasps = FindAntipodalGrasps(scene, scene.target, model, options.grasp, rng);
  result.grasps_found = static_cast<int>(grasps.size());
  if (grasps.empty()) {
    result.reason = "no_antipodal_grasp";
    return result;
  }
  // The first plan found wins, unless its lift is a fallback (shorter or backing out): then up to
  // full_lift_tries more grasps (within the first K) are tried for a plan with the full straight lift.
  int extra_tries = -1;  // >= 0 once a fallback-lift plan is held
  for (const Grasp& g : grasps) {
    if (result.grasps_tried >= options.max_grasps_tried || extra_tries >= options.full_lift_tries) break;
    ++result.grasps_tried;
    if (extra_tries >= 0) ++extra_tries;
    ArmGraspPlan plan = PlanGraspWithArm(scene, scene.target, model, world, g, options.arm, rng);
    if (plan.ok) {
      const bool full = plan.lift == LiftKind::Up;
      if (full || extra_tries < 0) {
        result.feasible = true;
        result.reason.clear();
        result.grasp_plan = std::move(plan);
      }
      if (full) return result;
      if (extra_tries < 0) extra_tries = 0;
      continue;
    }
    result.failures.push_back(plan.stage + "/" + plan.reason);
    if (result.reason.empty() && !result.feasible) result.reason = plan.reason;  // the best grasp's failure
  }
  return result;
}

}  // namespace wts
