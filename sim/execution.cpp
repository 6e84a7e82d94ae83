// Path following and skill execution on the true world, with collision monitoring and the Bullet judges
// (see execution.h).
#include "sim/execution.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "core/error.h"
#include "core/rng.h"
#include "core/stopwatch.h"
#include "perception/depth_noise.h"
#include "robot/fcl_shapes.h"
#include "robot/kinematics.h"
#include "sim/place_oracle.h"

namespace wts {

// ---- the true world ---------------------------------------------------------------------------------------
struct TrueWorld::Parts {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;
  std::vector<int> owner;  // scene object index per part
};

TrueWorld::TrueWorld(const Scene& scene)
    : scene_(scene), raycaster_(scene), collision_(CollisionWorld::FromScene(scene)) {
  if (scene.objects.size() < 2) throw InputError("true world: the scene has no target (objects[1])");
  auto parts = std::make_shared<Parts>();
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    for (const ConvexPart& part : scene.objects[i].model.parts) {
      auto obj = std::make_unique<fcl::CollisionObjectd>(MakeFclConvex(part.hull), scene.objects[i].X_WO);
      obj->computeAABB();
      parts->objects.push_back(std::move(obj));
      parts->owner.push_back(static_cast<int>(i));
    }
  }
  parts_ = std::move(parts);
}

HeldObject DefaultHeld() {
  HeldObject held;
  held.model = DefaultHeldObject();
  held.X_TH = TopDownHoldPose(held.model).inverse();
  const Eigen::AlignedBox3d b = held.model.mesh.Bounds();
  held.width = b.max().y() - b.min().y();  // TopDownHoldPose closes along y_H
  return held;
}

std::vector<Vec3> GripperPointsT(const RobotModel& model) {
  RobotData data(model);
  ForwardKinematics(model, &data, model.Home());
  const Isometry3 X_TW = ToolPose(model, data).inverse();
  std::vector<Vec3> out;
  for (int l : model.gripper_links()) {
    for (const LinkShape& shape : model.links()[l].shapes) {
      Vec3 half = Vec3::Zero();
      Vec3 centre_S = Vec3::Zero();  // the box's centre in S: a hull's bounding box need not be centred
      switch (shape.type) {
        case ShapeType::Sphere:
          half = Vec3::Constant(shape.size.x());
          break;
        case ShapeType::Cylinder:
          half = Vec3(shape.size.x(), shape.size.x(), 0.5 * shape.size.y());
          break;
        case ShapeType::Capsule:
          half = Vec3(shape.size.x(), shape.size.x(), 0.5 * shape.size.y() + shape.size.x());
          break;
        case ShapeType::Box:
          half = 0.5 * shape.size;
          break;
        case ShapeType::Convex: {
          const Eigen::AlignedBox3d box = shape.hull->hull.Bounds();
          half = 0.5 * box.sizes();
          centre_S = box.center();
          break;
        }
      }
      const Isometry3 X_TS = X_TW * data.X_WL[l] * shape.X_LS;
      for (int k = 0; k < 8; ++k)
        out.push_back(X_TS * (centre_S + Vec3((k & 1 ? 1 : -1) * half.x(), (k & 2 ? 1 : -1) * half.y(),
                                              (k & 4 ? 1 : -1) * half.z())));
    }
  }
  return out;
}

Eigen::AlignedBox3d HeldBoundsT(const HeldObject& held) {
  const Eigen::AlignedBox3d b = held.model.mesh.Bounds();
  Eigen::AlignedBox3d out;
  for (int k = 0; k < 8; ++k)
    out.extend(held.X_TH * b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)));
  return out;
}

bool ExecutionOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(control_rate > 0)) return fail("control_rate must be > 0");
  if (!(check_resolution > 0)) return fail("check_resolution must be > 0");
  if (!(damping >= 0)) return fail("damping must be >= 0");
  if (!(posture_gain >= 0)) return fail("posture_gain must be >= 0");
  if (!(velocity_scale > 0 && velocity_scale <= 1)) return fail("velocity_scale must be in (0, 1]");
  if (!(max_skill_time > 0)) return fail("max_skill_time must be > 0");
  if (!(lift_height >= 0)) return fail("lift_height must be >= 0");
  std::string k;
  if (wrist_width <= 0 || wrist_height <= 0 || wrist_width > 8192 || wrist_height > 8192)
    return fail("wrist camera resolution must be 1..8192 pixels per side");
  if (!gripper.IsValid(&k)) return fail("gripper: " + k);
  if (!lift.IsValid(&k)) return fail("lift: " + k);
  if (!drop.IsValid(&k)) return fail("drop: " + k);
  return true;
}

namespace {

// A rigid set of convex parts moving with the tool (held or carried object), checked against the world's
// parts (AABB pre-test, then GJK).
class AttachedObject {
 public:
  AttachedObject() = default;
  AttachedObject(const ObjectModel& model, const Isometry3& X_TO, int skip_owner)
      : X_TO_(X_TO), skip_(skip_owner) {
    for (const ConvexPart& part : model.parts)
      parts_.push_back(
          std::make_unique<fcl::CollisionObjectd>(MakeFclConvex(part.hull), Isometry3::Identity()));
  }
  bool Empty() const { return parts_.empty(); }
  // Index of the first scene object hit with the tool at X_WT, or -1.
  int FirstHit(const TrueWorld::Parts& world, const Isometry3& X_WT) {
    const Isometry3 X_WO = X_WT * X_TO_;
    for (auto& p : parts_) {
      p->setTransform(X_WO);
      p->computeAABB();
    }
    for (auto& p : parts_) {
      for (size_t k = 0; k < world.objects.size(); ++k) {
        if (world.owner[k] == skip_ || !p->getAABB().overlap(world.objects[k]->getAABB())) continue;
        fcl::CollisionRequestd request;
        fcl::CollisionResultd result;
        if (fcl::collide(p.get(), world.objects[k].get(), request, result) > 0) return world.owner[k];
      }
    }
    return -1;
  }

 private:
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> parts_;
  Isometry3 X_TO_ = Isometry3::Identity();
  int skip_ = -1;
};

std::vector<std::string> FingerLinks(const RobotModel& model) {
  std::vector<std::string> out;
  for (const char* name : {"left_finger", "right_finger"})
    if (model.FindLink(name) >= 0) out.push_back(name);
  return out;
}

// Farthest any part of the gripper (fingers, camera, tool) reaches from the last joint's origin, plus a link
// radius allowance: a generous constant keeps the bound valid for every robot we ship.
constexpr double kToolAllowance = 0.15;

}  // namespace

struct Executor::Impl {
  const RobotModel& model;
  const TrueWorld& world;
  Task task;
  ExecutionOptions options;
  RobotData data;
  std::unique_ptr<RobotCollider> all;   // every link vs every object
  std::unique_ptr<RobotCollider> body;  // all but the fingers vs every object (fingers may touch the target)
  std::unique_ptr<RobotCollider> fingers;  // the fingers vs everything but the target
  std::unique_ptr<RobotCollider> carry;    // every link vs everything but the target (carrying it)
  AttachedObject held;                     // place: the held object
  bool has_held = false;
  HeldObject held_object;
  AttachedObject carried;  // grasp lift: the target, rigidly with the tool
  bool carrying = false;
  double carry_start_z = 0.0;
  Eigen::VectorXd lever;    // (nq)
  Eigen::VectorXd posture;  // the skill's start configuration
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;
  DepthImage image, crop;
  std::vector<Eigen::Vector3f> target_points;
  uint16_t target_segment = 0;

  Impl(const RobotModel& m, const TrueWorld& w, Task t, const HeldObject* h, const ExecutionOptions& o)
      : model(m), world(w), task(t), options(WithRobotGripper(m, o)), data(m) {
    std::string why;
    if (!options.IsValid(&why)) throw InputError("execution options: " + why);
    if (task == Task::Place && !h) throw InputError("executor: the place task needs a held object");
    all = std::make_unique<RobotCollider>(model, world.collision());
    const std::vector<std::string> finger_names = FingerLinks(model);
    CollisionOptions b;
    b.ignore_links = finger_names;
    body = std::make_unique<RobotCollider>(model, world.collision(), b);
    CollisionOptions f;
    f.self_collision = false;
    f.ignore_objects = {world.target_name()};
    for (const RobotLink& link : model.links())
      if (!link.shapes.empty() &&
          std::find(finger_names.begin(), finger_names.end(), link.name) == finger_names.end())
        f.ignore_links.push_back(link.name);
    fingers = std::make_unique<RobotCollider>(model, world.collision(), f);
    CollisionOptions c;
    c.ignore_objects = {world.target_name()};
    carry = std::make_unique<RobotCollider>(model, world.collision(), c);
    if (h) {
      held = AttachedObject(h->model, h->X_TH, -1);
      has_held = true;
      held_object = *h;
    }
    // Lever arms: joint i moves everything past it; the distance from its axis to any such point is at most
    // the sum of the (fixed) distances between consecutive actuated joint origins past it, plus the tool
    // frame's distance from the last one and the allowance (the held object's size included).
    ForwardKinematics(model, &data, model.Home());
    const int nq = model.nq();
    lever.resize(nq);
    double held_radius = 0;
    if (h) {
      const Eigen::AlignedBox3d bb = h->model.mesh.Bounds();
      held_radius = (h->X_TH.translation().norm() + 0.5 * (bb.max() - bb.min()).norm());
    }
    const Vec3 tool = data.X_WL[model.tool_link()].translation();
    double tail = (tool - data.origin_W[model.actuated()[nq - 1]]).norm() + kToolAllowance + held_radius;
    for (int i = nq - 1; i >= 0; --i) {
      if (i < nq - 1)
        tail += (data.origin_W[model.actuated()[i + 1]] - data.origin_W[model.actuated()[i]]).norm();
      lever[i] = model.joints()[model.actuated()[i]].type == JointType::Prismatic ? 1.0 : tail;
    }
    const auto& segs = world.raycaster().Segments();
    for (size_t s = 0; s < segs.size(); ++s)
      if (segs[s].object == world.target_index()) target_segment = static_cast<uint16_t>(s + 1);
  }

  // After ForwardKinematics.
  bool FreeHere(bool allow_target_contact, Contact* contact) {
    if (carrying) {
      if (carry->InCollision(data, contact)) return false;
      const Isometry3& X_WT = data.X_WL[model.tool_link()];
      // The target leaves its support when the lift starts: check it once it has risen clear.
      if (X_WT.translation().z() - carry_start_z > 0.015) {
        const int hit = carried.FirstHit(world.parts(), X_WT);
        if (hit >= 0) {
          if (contact) *contact = Contact{world.target_name(), world.scene().objects[hit].name, false};
          return false;
        }
      }
      return true;
    }
    if (allow_target_contact) {
      if (body->InCollision(data, contact)) return false;
      if (fingers->InCollision(data, contact)) return false;
    } else if (all->InCollision(data, contact)) {
      return false;
    }
    if (has_held) {
      const int hit = held.FirstHit(world.parts(), data.X_WL[model.tool_link()]);
      if (hit >= 0) {
        if (contact) *contact = Contact{"held", world.scene().objects[hit].name, false};
        return false;
      }
    }
    return true;
  }

  bool Free(const Eigen::VectorXd& q, bool allow, Contact* contact) {
    ForwardKinematics(model, &data, q);
    return FreeHere(allow, contact);
  }

  bool MotionFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b, bool allow, Contact* contact,
                  long* checks) {
    const double travel = ((b - a).cwiseAbs().array() * lever.array()).sum();
    const int n = std::max(1, static_cast<int>(std::ceil(travel / options.check_resolution)));
    for (int k = 1; k <= n; ++k) {
      const Eigen::VectorXd q = a + (b - a) * (static_cast<double>(k) / n);
      if (checks) ++*checks;
      if (!Free(q, allow, contact)) return false;
    }
    return true;
  }

  // Wrist camera render -> noisy, distorted segmentation -> target points in W. The noise models are local
  // (a pixel's value depends on pixels within a few of it), so they run on the target's bounding window
  // plus a margin wider than their reach (Kinect shift, boundary band): the target pixels come out as they
  // would from the full image, at a fraction of the cost.
  void SeeTarget(const Isometry3& X_WC, uint64_t key) {
    DepthCamera cam;
    cam.name = "wrist";
    const CameraModel& wrist = model.wrist_camera_model();
    cam.K = wrist.Intrinsics(options.wrist_width, options.wrist_height);
    cam.min_depth = wrist.min_depth;
    cam.max_depth = wrist.max_depth;
    cam.X_WC = X_WC;
    world.raycaster().Render(cam, &image, 1);
    target_points.clear();
    if (target_segment == 0) return;
    int u0 = image.width, v0 = image.height, u1 = -1, v1 = -1;
    for (int v = 0; v < image.height; ++v)
      for (int u = 0; u < image.width; ++u)
        if (image.segment[image.Index(u, v)] == target_segment) {
          u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
        }
    if (u1 < 0) return;
    const int m =
        options.noise.boundary_px + 4 + static_cast<int>(std::ceil(4 * options.noise.kinect_shift_px));
    u0 = std::max(0, u0 - m), v0 = std::max(0, v0 - m);
    u1 = std::min(image.width - 1, u1 + m), v1 = std::min(image.height - 1, v1 + m);
    crop.Resize(u1 - u0 + 1, v1 - v0 + 1);
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u) {
        const size_t src = image.Index(u, v), dst = crop.Index(u - u0, v - v0);
        crop.depth[dst] = image.depth[src];
        crop.segment[dst] = image.segment[src];
        crop.cos_incidence[dst] = image.cos_incidence[src];
      }
    ApplyDepthNoise(options.noise, cam.K, key, &crop);
    DistortSegmentation(options.noise, Mix64(key ^ 0x5E6u), &crop);
    for (int v = 0; v < crop.height; ++v)
      for (int u = 0; u < crop.width; ++u) {
        const size_t i = crop.Index(u, v);
        const float z = crop.depth[i];
        if (crop.segment[i] != target_segment || !(z > 0)) continue;
        target_points.push_back((X_WC * (cam.RayC(u + u0, v + v0) * static_cast<double>(z))).cast<float>());
      }
  }

  // The redundancy holds the posture the motion started from (null-space pull towards `posture`), so the
  // elbow does not wander into the robot's own base.
  // Joints at a limit that the solution would push further are taken out (their Jacobian columns zeroed)
  // and the rest re-solved, so the redundancy works around the limit instead of stalling on it.
  Eigen::VectorXd JointVelocity(const Vec6& twist, const Eigen::VectorXd& q) {
    PointJacobian(model, data, model.tool_link(), Vec3::Zero(), &J);
    const double dt = 1.0 / options.control_rate;
    Eigen::VectorXd qd;
    for (int pass = 0; pass < 3; ++pass) {
      Eigen::Matrix<double, 6, 6> A = J * J.transpose();
      A.diagonal().array() += options.damping * options.damping;
      const auto ldlt = A.ldlt();
      qd = J.transpose() * ldlt.solve(twist);
      if (options.posture_gain > 0 && posture.size() == q.size()) {
        Eigen::VectorXd pull = options.posture_gain * (posture - q);
        for (int i = 0; i < q.size(); ++i)
          if (J.col(i).isZero()) pull[i] = 0;
        qd += pull - J.transpose() * ldlt.solve(J * pull);
      }
      bool changed = false;
      for (int i = 0; i < q.size(); ++i) {
        const double next = q[i] + qd[i] * dt;
        if ((next > model.upper()[i] || next < model.lower()[i]) && !J.col(i).isZero()) {
          J.col(i).setZero();
          changed = true;
        }
      }
      if (!changed) break;
    }
    double s = 1.0;
    for (int i = 0; i < qd.size(); ++i)
      s = std::max(s, std::abs(qd[i]) / (options.velocity_scale * model.velocity_limits()[i]));
    return qd / s;
  }

  Eigen::VectorXd Clamp(const Eigen::VectorXd& q) const {
    return q.cwiseMax(model.lower()).cwiseMin(model.upper());
  }
};

ExecutionOptions WithRobotGripper(const RobotModel& model, ExecutionOptions options) {
  const GripperDescription& g = model.gripper();
  if (g.max_opening) options.gripper.max_opening = *g.max_opening;
  if (g.pad_size) {
    options.gripper.pad_length = g.pad_size->x();
    options.gripper.pad_thickness = g.pad_size->y();
    options.gripper.pad_height = g.pad_size->z();
  }
  return options;
}

ScriptedSkillOptions WithRobotGripper(const RobotModel& model, ScriptedSkillOptions options) {
  const GripperDescription& g = model.gripper();
  if (g.max_opening) options.max_opening = *g.max_opening;
  if (g.finger_half) {
    options.gripper_half_length = g.finger_half->x();
    options.gripper_half_height = g.finger_half->y();
  }
  if (g.palm_half) {
    options.palm_half_length = g.palm_half->x();
    options.palm_half_width = g.palm_half->y();
  }
  if (g.palm_offset) options.palm_offset = *g.palm_offset;
  if (options.gripper_points_T.empty()) options.gripper_points_T = GripperPointsT(model);
  return options;
}

Executor::Executor(const RobotModel& model, const TrueWorld& world, Task task, const HeldObject* held,
                   const ExecutionOptions& options)
    : impl_(std::make_unique<Impl>(model, world, task, held, options)) {}
Executor::~Executor() = default;

const Eigen::VectorXd& Executor::lever_arms() const {
  return impl_->lever;
}

bool Executor::Free(const Eigen::VectorXd& q, bool allow_target_contact, Contact* contact) {
  return impl_->Free(q, allow_target_contact, contact);
}

bool Executor::MotionFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b, bool allow_target_contact,
                          Contact* contact) {
  return impl_->MotionFree(a, b, allow_target_contact, contact, nullptr);
}

namespace {
std::string CollisionReason(const char* stage, const Contact& c) {
  return std::string(c.self ? "self_collision" : stage) + ":" + c.link + ":" + c.object;
}

void CheckQ(const RobotModel& model, const Eigen::VectorXd& q, const char* what) {
  if (q.size() != model.nq())
    throw InputError(std::string(what) + ": expected " + std::to_string(model.nq()) + " joint values, got " +
                     std::to_string(q.size()));
  if (!q.allFinite()) throw InputError(std::string(what) + ": non-finite joint value");
  for (int i = 0; i < q.size(); ++i)
    if (q[i] < model.lower()[i] - 1e-9 || q[i] > model.upper()[i] + 1e-9)
      throw InputError(std::string(what) + ": " + model.joint_names()[i] + " = " + std::to_string(q[i]) +
                       " outside its limits");
}
}  // namespace

StageResult Executor::ExecutePath(const std::vector<Eigen::VectorXd>& path) {
  Impl& m = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  StageResult r;
  if (path.empty()) throw InputError("execute path: the path is empty");
  for (const auto& q : path) CheckQ(m.model, q, "execute path");
  r.q_final = path.front();
  if (!m.Free(path.front(), false, &r.contact)) {
    r.reason = CollisionReason("path_collision", r.contact);
    r.ms = MsSince(t0);
    return r;
  }
  ++r.checks;
  for (size_t i = 1; i < path.size(); ++i) {
    if (!m.MotionFree(path[i - 1], path[i], false, &r.contact, &r.checks)) {
      r.reason = CollisionReason("path_collision", r.contact);
      r.ms = MsSince(t0);
      ForwardKinematics(m.model, &m.data, r.q_final);
      r.X_WT_final = ToolPose(m.model, m.data);
      return r;
    }
    r.q_final = path[i];
  }
  ForwardKinematics(m.model, &m.data, r.q_final);
  r.X_WT_final = ToolPose(m.model, m.data);
  r.ok = true;
  r.ms = MsSince(t0);
  return r;
}

StageResult Executor::RunSkill(Skill& skill, const Eigen::VectorXd& q_start, uint64_t key,
                               std::vector<Eigen::VectorXd>* trajectory) {
  Impl& m = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  CheckQ(m.model, q_start, "run skill");
  StageResult r;
  const bool grasp = m.task == Task::Grasp;
  const double dt = 1.0 / m.options.control_rate;
  const int max_steps = static_cast<int>(std::ceil(m.options.max_skill_time * m.options.control_rate));
  Eigen::VectorXd q = q_start;
  if (trajectory) trajectory->assign(1, q);
  auto finish = [&](bool ok, std::string reason) {
    r.ok = ok;
    r.reason = std::move(reason);
    r.q_final = q;
    ForwardKinematics(m.model, &m.data, q);
    r.X_WT_final = ToolPose(m.model, m.data);
    r.ms = MsSince(t0);
    return r;
  };
  m.carrying = false;
  m.posture = q_start;
  ++r.checks;
  if (!m.Free(q, grasp, &r.contact)) return finish(false, CollisionReason("skill_collision", r.contact));
  skill.Reset();
  SkillAction action;
  for (int step = 0;; ++step) {
    if (step >= max_steps) return finish(false, "skill_timeout");
    ForwardKinematics(m.model, &m.data, q);
    SkillObservation obs;
    obs.X_WC = WristCameraPose(m.model, m.data);
    obs.X_WT = ToolPose(m.model, m.data);
    obs.time = step * dt;
    m.SeeTarget(obs.X_WC, StreamKey({key, static_cast<uint64_t>(step)}));
    obs.target_points_W = &m.target_points;
    action = skill.Act(obs);
    r.steps = step + 1;
    if (action.give_up) return finish(false, action.reason.empty() ? "skill_gave_up" : action.reason);
    if (action.gripper != GripperCommand::None) break;
    if (!action.twist_W.allFinite()) return finish(false, "skill_output_not_finite");
    const Eigen::VectorXd next = m.Clamp(q + m.JointVelocity(action.twist_W, q) * dt);
    if (!m.MotionFree(q, next, grasp, &r.contact, &r.checks))
      return finish(false, CollisionReason("skill_collision", r.contact));
    q = next;
    if (trajectory) trajectory->push_back(q);
  }
  ForwardKinematics(m.model, &m.data, q);
  const Isometry3 X_WT = ToolPose(m.model, m.data);
  if (grasp) {
    if (action.gripper != GripperCommand::Close) return finish(false, "wrong_gripper_action");
    // Lift straight up with the target carried (the same servo, checked the same way).
    const ObjectModel& target = m.world.scene().objects[m.world.target_index()].model;
    m.carried = AttachedObject(target, X_WT.inverse() * m.world.scene().objects[m.world.target_index()].X_WO,
                               m.world.target_index());
    m.carrying = true;
    m.carry_start_z = X_WT.translation().z();
    const Vec3 goal = X_WT.translation() + Vec3(0, 0, m.options.lift_height);
    for (int step = 0; step < static_cast<int>(2.0 * m.options.control_rate); ++step) {
      ForwardKinematics(m.model, &m.data, q);
      const Vec3 e = goal - ToolPose(m.model, m.data).translation();
      if (e.norm() < 0.005) break;
      Vec6 twist = Vec6::Zero();
      twist.head<3>() = e.normalized() * std::min(0.2, std::max(3.0 * e.norm(), 0.03));
      const Eigen::VectorXd next = m.Clamp(q + m.JointVelocity(twist, q) * dt);
      if (!m.MotionFree(q, next, false, &r.contact, &r.checks)) {
        m.carrying = false;
        return finish(false, CollisionReason("skill_collision", r.contact));
      }
      q = next;
      if (trajectory) trajectory->push_back(q);
    }
    m.carrying = false;
    const auto tj = std::chrono::steady_clock::now();
    LiftOptions lift = m.options.lift;
    lift.lift_height = m.options.lift_height;
    const LiftResult judged =
        LiftTest(m.world.scene(), m.world.target_index(), X_WT, m.options.gripper, lift);
    r.judge_ms = MsSince(tj);
    r.judge_detail = ToJson(judged);
    return finish(judged.held, judged.held ? "success" : judged.reason);
  }
  if (action.gripper != GripperCommand::Open) return finish(false, "wrong_gripper_action");
  const auto tj = std::chrono::steady_clock::now();
  const PlaceResult judged = DropTest(m.world.scene(), m.world.target_index(), m.held_object.model,
                                      X_WT * m.held_object.X_TH, m.options.drop);
  r.judge_ms = MsSince(tj);
  r.judge_detail = ToJson(judged);
  return finish(judged.inside, judged.inside ? "success" : judged.reason);
}

}  // namespace wts
