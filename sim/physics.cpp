// Bullet physics judges (see physics.h). Bullet is the float build: doubles are converted at the boundary.
#include "sim/physics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include <LinearMath/btConvexHullComputer.h>
#include <btBulletDynamicsCommon.h>

#include "core/error.h"
#include "core/json_writer.h"

namespace wts {
namespace {

constexpr double kGravity = 9.81;
constexpr double kTableBoxThickness = 0.5;  // m: the table top becomes a box this thick (top face kept)

bool Finite(double v) {
  return std::isfinite(v);
}
bool Positive(double v) {
  return Finite(v) && v > 0.0;
}
bool NonNegative(double v) {
  return Finite(v) && v >= 0.0;
}

bool Fail(std::string* why, const std::string& text) {
  if (why) *why = text;
  return false;
}

bool PhysicsValid(const PhysicsOptions& o, std::string* why) {
  if (!Positive(o.time_step) || o.time_step > 0.05)
    return Fail(why, "physics.time_step must be in (0, 0.05]");
  if (o.solver_iterations < 1 || o.solver_iterations > 1000)
    return Fail(why, "physics.solver_iterations out of [1, 1000]");
  if (!NonNegative(o.margin) || o.margin > 0.01) return Fail(why, "physics.margin must be in [0, 0.01]");
  if (!NonNegative(o.object_friction) || !NonNegative(o.support_friction))
    return Fail(why, "physics friction must be >= 0");
  if (!NonNegative(o.restitution) || o.restitution > 1.0)
    return Fail(why, "physics.restitution must be in [0, 1]");
  return true;
}

btVector3 ToBt(const Vec3& v) {
  return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z()));
}
Vec3 FromBt(const btVector3& v) {
  return Vec3(v.x(), v.y(), v.z());
}

btTransform ToBt(const Isometry3& X) {
  const Mat3 R = X.linear();
  btMatrix3x3 basis(btScalar(R(0, 0)), btScalar(R(0, 1)), btScalar(R(0, 2)), btScalar(R(1, 0)),
                    btScalar(R(1, 1)), btScalar(R(1, 2)), btScalar(R(2, 0)), btScalar(R(2, 1)),
                    btScalar(R(2, 2)));
  return btTransform(basis, ToBt(Vec3(X.translation())));
}

Isometry3 FromBt(const btTransform& T) {
  const btQuaternion q = T.getRotation();  // re-orthonormalised through the quaternion
  Eigen::Quaterniond qd(q.w(), q.x(), q.y(), q.z());
  qd.normalize();
  return MakePose(FromBt(T.getOrigin()), qd.toRotationMatrix());
}

// Mass properties of a closed mesh per unit density: volume, centre of mass, inertia about the COM.
struct MassProps {
  double volume = 0.0;
  Vec3 com = Vec3::Zero();
  Mat3 inertia = Mat3::Zero();  // per unit density
};

MassProps MeshMassProps(const TriMesh& mesh) {
  MassProps m;
  Mat3 C = Mat3::Zero();  // second moment about the origin
  Vec3 first = Vec3::Zero();
  for (int f = 0; f < mesh.NumFaces(); ++f) {
    const Vec3 a = mesh.V.col(mesh.F(0, f)), b = mesh.V.col(mesh.F(1, f)), c = mesh.V.col(mesh.F(2, f));
    const double v = a.dot(b.cross(c)) / 6.0;
    const Vec3 s = a + b + c;
    m.volume += v;
    first += v * s / 4.0;
    C += (v / 20.0) * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  if (!(m.volume > 1e-12) || !first.allFinite() || !C.allFinite()) return MassProps{};
  m.com = first / m.volume;
  C -= m.volume * m.com * m.com.transpose();
  m.inertia = C.trace() * Mat3::Identity() - C;
  return m;
}

// Body frame C of a dynamic object: at its centre of mass, along its principal axes.
struct BodyFrame {
  Isometry3 X_OC = Isometry3::Identity();
  Vec3 principal_inertia = Vec3::Zero();  // kg m^2
};

BodyFrame MakeBodyFrame(const ObjectModel& model) {
  MassProps m = MeshMassProps(model.mesh);
  if (m.volume <= 0.0) {  // degenerate mesh: a solid box over the parts' bounds
    Eigen::AlignedBox3d box;
    for (const ConvexPart& part : model.parts) {
      if (!part.hull.Empty()) box.extend(part.hull.Bounds());
    }
    const Vec3 size = box.isEmpty() ? Vec3::Constant(0.01) : Vec3(box.sizes().cwiseMax(1e-3));
    m.volume = size.prod();
    m.com = box.isEmpty() ? Vec3::Zero() : Vec3(box.center());
    const Vec3 sq = size.cwiseProduct(size);
    m.inertia = (m.volume / 12.0) * Vec3(sq.y() + sq.z(), sq.x() + sq.z(), sq.x() + sq.y()).asDiagonal();
  }
  Eigen::SelfAdjointEigenSolver<Mat3> eig(m.inertia);
  Mat3 R = eig.eigenvectors();
  if (R.determinant() < 0) R.col(2) = -R.col(2);
  BodyFrame frame;
  frame.X_OC = MakePose(m.com, R);
  const double density = model.mass / m.volume;
  // A floor on the principal moments keeps thin or needle-like objects integrable.
  const double floor = 1e-3 * eig.eigenvalues().cwiseAbs().maxCoeff() + 1e-12;
  frame.principal_inertia = (density * eig.eigenvalues().cwiseMax(floor));
  return frame;
}

// One Bullet world with everything it owns. Destruction: bodies leave the world first (destructor), then
// members go in reverse declaration order: bodies, motion states, shapes, world, solver, broadphase, ...
class World {
 public:
  explicit World(const PhysicsOptions& options) : options_(options) {
    config_ = std::make_unique<btDefaultCollisionConfiguration>();
    dispatcher_ = std::make_unique<btCollisionDispatcher>(config_.get());
    broadphase_ = std::make_unique<btDbvtBroadphase>();
    solver_ = std::make_unique<btSequentialImpulseConstraintSolver>();
    world_ = std::make_unique<btDiscreteDynamicsWorld>(dispatcher_.get(), broadphase_.get(), solver_.get(),
                                                       config_.get());
    world_->setGravity(btVector3(0, 0, btScalar(-kGravity)));
    btContactSolverInfo& solver = world_->getSolverInfo();
    solver.m_numIterations = options.solver_iterations;
    // Two friction directions per contact point: with one, Bullet resists sliding only along the current
    // slip direction and a pinched object creeps sideways out of the pads.
    solver.m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;
  }
  ~World() {
    for (auto it = bodies_.rbegin(); it != bodies_.rend(); ++it) world_->removeRigidBody(it->get());
  }
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Compound of the convex parts (points mapped by X_SO into the shape frame S). Returns nullptr if no part
  // has any vertex.
  btCollisionShape* Compound(const ObjectModel& model, const Isometry3& X_SO) {
    auto compound = std::make_unique<btCompoundShape>();
    for (const ConvexPart& part : model.parts) AddHull(compound.get(), part.hull.V, X_SO);
    if (compound->getNumChildShapes() == 0) AddHull(compound.get(), model.mesh.V, X_SO);
    if (compound->getNumChildShapes() == 0) return nullptr;
    return Keep(std::move(compound));
  }

  btCollisionShape* Box(const Vec3& half_extents) {
    auto box = std::make_unique<btBoxShape>(ToBt(half_extents));  // margin inside the extents
    if (options_.polyhedral_contacts) box->initializePolyhedralFeatures();
    return Keep(std::move(box));
  }

  btRigidBody* AddBody(btCollisionShape* shape, const Isometry3& X_WC, double mass, const Vec3& inertia,
                       double friction) {
    motion_states_.push_back(std::make_unique<btDefaultMotionState>(ToBt(X_WC)));
    btRigidBody::btRigidBodyConstructionInfo info(btScalar(mass), motion_states_.back().get(), shape,
                                                  ToBt(inertia));
    info.m_friction = btScalar(friction);
    info.m_restitution = btScalar(options_.restitution);
    bodies_.push_back(std::make_unique<btRigidBody>(info));
    btRigidBody* body = bodies_.back().get();
    world_->addRigidBody(body);
    return body;
  }

  btRigidBody* AddKinematic(btCollisionShape* shape, const Isometry3& X_WC, double friction) {
    btRigidBody* body = AddBody(shape, X_WC, 0.0, Vec3::Zero(), friction);
    body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    body->setActivationState(DISABLE_DEACTIVATION);
    return body;
  }

  // Every scene object but `skip` as a static body (the table a thick box).
  void AddStaticScene(const Scene& scene, int skip) {
    for (int i = 0; i < static_cast<int>(scene.objects.size()); ++i) {
      if (i == skip) continue;
      const SceneObject& object = scene.objects[i];
      if (object.role == Role::Table && !object.model.mesh.Empty()) {
        const Eigen::AlignedBox3d b = object.model.mesh.Bounds();
        const double thickness = std::max(kTableBoxThickness, b.sizes().z());
        const Vec3 half(0.5 * b.sizes().x(), 0.5 * b.sizes().y(), 0.5 * thickness);
        const Vec3 centre(b.center().x(), b.center().y(), b.max().z() - 0.5 * thickness);
        AddBody(Box(half), object.X_WO * MakePose(centre), 0.0, Vec3::Zero(), options_.support_friction);
        continue;
      }
      btCollisionShape* shape = Compound(object.model, Isometry3::Identity());
      if (shape) AddBody(shape, object.X_WO, 0.0, Vec3::Zero(), options_.support_friction);
    }
  }

  // The dynamic object: body frame C at X_WO * X_OC.
  btRigidBody* AddDynamic(const ObjectModel& model, const Isometry3& X_WO, const BodyFrame& frame,
                          const std::string& what) {
    if (!Positive(model.mass)) throw InputError(what + ": mass must be > 0");
    btCollisionShape* shape = Compound(model, frame.X_OC.inverse());
    if (!shape) throw InputError(what + ": no convex geometry (empty parts and mesh)");
    btRigidBody* body =
        AddBody(shape, X_WO * frame.X_OC, model.mass, frame.principal_inertia, options_.object_friction);
    body->setActivationState(DISABLE_DEACTIVATION);
    return body;
  }

  void Step() { world_->stepSimulation(btScalar(options_.time_step), 0, btScalar(options_.time_step)); }

  // Nearest contact distance between two bodies over the current manifolds (+inf if none).
  double ContactDistance(const btCollisionObject* a, const btCollisionObject* b) const {
    double nearest = std::numeric_limits<double>::infinity();
    for (int m = 0; m < dispatcher_->getNumManifolds(); ++m) {
      const btPersistentManifold* manifold = dispatcher_->getManifoldByIndexInternal(m);
      const bool pair = (manifold->getBody0() == a && manifold->getBody1() == b) ||
                        (manifold->getBody0() == b && manifold->getBody1() == a);
      if (!pair) continue;
      for (int p = 0; p < manifold->getNumContacts(); ++p) {
        nearest = std::min(nearest, double(manifold->getContactPoint(p).getDistance()));
      }
    }
    return nearest;
  }

 private:
  btCollisionShape* Keep(std::unique_ptr<btCollisionShape> shape) {
    shapes_.push_back(std::move(shape));
    return shapes_.back().get();
  }

  // A hull of the points (mapped by X_SO), shrunk by the margin so that hull + margin ~ the true surface.
  void AddHull(btCompoundShape* compound, const Eigen::Matrix3Xd& V_O, const Isometry3& X_SO) {
    if (V_O.cols() == 0 || !V_O.allFinite()) return;
    std::vector<double> coords;
    coords.reserve(3 * V_O.cols());
    for (int i = 0; i < V_O.cols(); ++i) {
      const Vec3 p = X_SO * Vec3(V_O.col(i));
      coords.insert(coords.end(), {p.x(), p.y(), p.z()});
    }
    const double margin = options_.margin;
    auto shape = std::make_unique<btConvexHullShape>();
    btConvexHullComputer hull;
    const btScalar shift = options_.polyhedral_contacts
                               ? btScalar(-1)
                               : hull.compute(coords.data(), 3 * int(sizeof(double)), int(V_O.cols()),
                                              btScalar(margin), btScalar(0.25));
    if (shift >= 0 && hull.vertices.size() >= 4) {
      for (int i = 0; i < hull.vertices.size(); ++i) shape->addPoint(hull.vertices[i], false);
      // Exact surface when the whole margin could be taken off; a thin wall keeps a little inflation.
      shape->setMargin(btScalar(std::max(std::min<double>(margin, double(shift)), 0.2 * margin)));
    } else {  // the raw points (polyhedral clipping ignores the margin; else flat or degenerate)
      for (int i = 0; i < V_O.cols(); ++i) {
        shape->addPoint(
            btVector3(btScalar(coords[3 * i]), btScalar(coords[3 * i + 1]), btScalar(coords[3 * i + 2])),
            false);
      }
      shape->setMargin(btScalar(margin));
    }
    shape->recalcLocalAabb();
    if (options_.polyhedral_contacts && V_O.cols() >= 4) shape->initializePolyhedralFeatures();
    compound->addChildShape(btTransform::getIdentity(), shape.get());
    Keep(std::move(shape));
  }

  PhysicsOptions options_;
  std::unique_ptr<btDefaultCollisionConfiguration> config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver_;
  std::unique_ptr<btDiscreteDynamicsWorld> world_;
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<btDefaultMotionState>> motion_states_;
  std::vector<std::unique_ptr<btRigidBody>> bodies_;
};

Isometry3 BodyPose(const btRigidBody* body) {
  return FromBt(body->getWorldTransform());
}

void SetKinematicPose(btRigidBody* body, const Isometry3& X_W) {
  body->getMotionState()->setWorldTransform(ToBt(X_W));
}

double SmoothStep(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);
}

int Steps(double seconds, double dt) {
  return static_cast<int>(std::ceil(seconds / dt - 1e-9));
}

void CheckIndex(const Scene& scene, int index, const char* what) {
  if (index < 0 || index >= static_cast<int>(scene.objects.size())) {
    throw InputError(std::string(what) + ": object index " + std::to_string(index) + " out of range (" +
                     std::to_string(scene.objects.size()) + " objects)");
  }
}

}  // namespace

bool GripperGeometry::IsValid(std::string* why) const {
  if (!Positive(pad_length) || !Positive(pad_thickness) || !Positive(pad_height)) {
    return Fail(why, "gripper pad sizes must be > 0");
  }
  if (!Positive(max_opening) || max_opening > 1.0) return Fail(why, "gripper.max_opening must be in (0, 1]");
  return true;
}

bool LiftOptions::IsValid(std::string* why) const {
  if (!PhysicsValid(physics, why)) return false;
  if (!Finite(initial_opening)) return Fail(why, "lift.initial_opening must be finite");
  if (!Positive(close_speed)) return Fail(why, "lift.close_speed must be > 0");
  if (!NonNegative(squeeze) || squeeze > 0.02) return Fail(why, "lift.squeeze must be in [0, 0.02]");
  if (!Finite(pad_stiffness) || !NonNegative(pad_damping))
    return Fail(why, "lift pad stiffness/damping invalid");
  if (!NonNegative(contact_tolerance)) return Fail(why, "lift.contact_tolerance must be >= 0");
  if (!NonNegative(settle_time) || settle_time > 10) return Fail(why, "lift.settle_time must be in [0, 10]");
  if (!Finite(lift_height) || !Positive(lift_time) || lift_time > 10)
    return Fail(why, "lift height/time invalid");
  if (!NonNegative(hold_time) || hold_time > 10) return Fail(why, "lift.hold_time must be in [0, 10]");
  if (!Finite(min_rise)) return Fail(why, "lift.min_rise must be finite");
  return true;
}

bool DropOptions::IsValid(std::string* why) const {
  if (!PhysicsValid(physics, why)) return false;
  if (!Positive(max_time) || max_time > 60) return Fail(why, "drop.max_time must be in (0, 60]");
  if (!NonNegative(rest_time) || rest_time > max_time)
    return Fail(why, "drop.rest_time must be in [0, max_time]");
  if (!Positive(rest_linear_speed) || !Positive(rest_angular_speed))
    return Fail(why, "drop rest speeds must be > 0");
  if (!NonNegative(floor_tolerance)) return Fail(why, "drop.floor_tolerance must be >= 0");
  if (!NonNegative(rim_tolerance)) return Fail(why, "drop.rim_tolerance must be >= 0");
  if (!NonNegative(rolling_friction) || rolling_friction > 0.1)
    return Fail(why, "drop.rolling_friction must be in [0, 0.1] m");
  if (!NonNegative(spinning_friction) || spinning_friction > 0.1)
    return Fail(why, "drop.spinning_friction must be in [0, 0.1] m");
  return true;
}

LiftResult LiftTest(const Scene& scene, int object_index, const Isometry3& X_WT,
                    const GripperGeometry& gripper, const LiftOptions& options) {
  CheckIndex(scene, object_index, "LiftTest");
  std::string why;
  if (!gripper.IsValid(&why) || !options.IsValid(&why)) throw InputError("LiftTest: " + why);
  if (!X_WT.matrix().allFinite()) throw InputError("LiftTest: X_WT is not finite");
  const SceneObject& object = scene.objects[object_index];
  if (object.role == Role::Table) throw InputError("LiftTest: object " + object.name + " is the table");
  const double opening = options.initial_opening < 0 ? gripper.max_opening : options.initial_opening;
  if (opening > gripper.max_opening + 1e-9) throw InputError("LiftTest: initial_opening exceeds max_opening");

  World world(options.physics);
  world.AddStaticScene(scene, object_index);
  const BodyFrame frame = MakeBodyFrame(object.model);
  btRigidBody* body = world.AddDynamic(object.model, object.X_WO, frame, "LiftTest: " + object.name);

  // Pads: offset[k] = distance of pad k's inner face from the tool centre along its side of y.
  const Vec3 half(0.5 * gripper.pad_length, 0.5 * gripper.pad_thickness, 0.5 * gripper.pad_height);
  btCollisionShape* pad_shape = world.Box(half);
  const double sides[2] = {1.0, -1.0};
  double offset[2] = {0.5 * opening, 0.5 * opening};
  auto pad_pose = [&](int k, double lift) {
    return MakePose(Vec3(0, 0, lift)) * X_WT * MakePose(Vec3(0, sides[k] * (offset[k] + half.y()), 0));
  };
  btRigidBody* pads[2];
  for (int k = 0; k < 2; ++k) {
    pads[k] = world.AddKinematic(pad_shape, pad_pose(k, 0.0), 1.0);
    // Soft pad contacts: the squeeze becomes a grip force (stiffness x squeeze) instead of a rigid pinch
    // between two kinematic bodies, which jitters and lets the object slip.
    if (options.pad_stiffness > 0) {
      pads[k]->setContactStiffnessAndDamping(btScalar(options.pad_stiffness), btScalar(options.pad_damping));
    }
  }

  const double dt = options.physics.time_step;
  LiftResult result;
  auto step = [&](double lift) {
    for (int k = 0; k < 2; ++k) SetKinematicPose(pads[k], pad_pose(k, lift));
    world.Step();
    ++result.steps;
  };
  for (int i = 0; i < Steps(options.settle_time, dt); ++i) step(0.0);

  // Close: each pad moves until it touches, then squeezes on; both stop at the centre at the latest.
  bool touched[2] = {false, false};
  if (options.close) {
    const double per_step = options.close_speed * dt;
    double squeeze_left[2] = {options.squeeze, options.squeeze};
    const int max_steps = Steps(opening / per_step + 2.0 * options.squeeze / per_step, 1.0) + 2;
    for (int i = 0; i < max_steps; ++i) {
      bool moving = false;
      for (int k = 0; k < 2; ++k) {
        if (!touched[k]) {
          touched[k] = world.ContactDistance(pads[k], body) <= options.contact_tolerance;
        }
        double move = 0.0;
        if (!touched[k]) {
          move = std::min(per_step, offset[k]);
        } else if (squeeze_left[k] > 0.0) {
          move = std::min({per_step, squeeze_left[k], offset[k]});
          squeeze_left[k] -= move;
        }
        offset[k] -= move;
        moving = moving || move > 0.0;
      }
      if (!moving) break;
      step(0.0);
    }
  }
  result.touched_left = touched[0];
  result.touched_right = touched[1];

  const Vec3 start = FromBt(body->getCenterOfMassPosition());
  const int lift_steps = Steps(options.lift_time, dt);
  for (int i = 1; i <= lift_steps; ++i) step(options.lift_height * SmoothStep(double(i) / lift_steps));
  for (int i = 0; i < Steps(options.hold_time, dt); ++i) step(options.lift_height);

  const Vec3 end = FromBt(body->getCenterOfMassPosition());
  result.X_WO_final = BodyPose(body) * frame.X_OC.inverse();
  result.lift_distance = end.z() - start.z();
  result.final_gap = offset[0] + offset[1];
  result.sim_time = result.steps * dt;
  // The centre of mass between the pads' inner planes (the tool frame at the end of the lift).
  const Vec3 p_TM = (MakePose(Vec3(0, 0, options.lift_height)) * X_WT).inverse() * end;
  const bool between = p_TM.y() <= offset[0] && p_TM.y() >= -offset[1];
  result.held = (touched[0] || touched[1]) && result.lift_distance >= options.min_rise && between;
  if (result.held) {
    result.reason = "held";
  } else {
    result.reason = (touched[0] || touched[1]) ? "grasp_slipped" : "empty_grasp";
  }
  return result;
}

namespace {
constexpr JsonNumberFormat kGeneral5{false, 5};  // "%.5g"
}  // namespace

std::string ToJson(const LiftResult& r) {
  return JsonObjectWriter()
      .String("reason", r.reason)
      .Number("lift_distance", r.lift_distance, kGeneral5)
      .Number("final_gap", r.final_gap, kGeneral5)
      .Number("sim_time", r.sim_time, kGeneral5)
      .Finish();
}

std::string ToJson(const PlaceResult& r) {
  return JsonObjectWriter()
      .String("reason", r.reason)
      .Bool("in_opening", r.in_opening)
      .Number("final_speed", r.final_speed, kGeneral5)
      .Number("final_angular_speed", r.final_angular_speed, kGeneral5)
      .Number("sim_time", r.sim_time, kGeneral5)
      .Finish();
}

PlaceResult DropTest(const Scene& scene, int container_index, const ObjectModel& held,
                     const Isometry3& X_WO_release, const DropOptions& options) {
  CheckIndex(scene, container_index, "DropTest");
  std::string why;
  if (!options.IsValid(&why)) throw InputError("DropTest: " + why);
  if (!X_WO_release.matrix().allFinite()) throw InputError("DropTest: X_WO_release is not finite");
  const SceneObject& container = scene.objects[container_index];
  if (!container.model.opening)
    throw InputError("DropTest: object " + container.name + " has no container opening");
  const ContainerOpening& opening = *container.model.opening;

  World world(options.physics);
  world.AddStaticScene(scene, -1);
  const BodyFrame frame = MakeBodyFrame(held);
  btRigidBody* body = world.AddDynamic(held, X_WO_release, frame, "DropTest: held object");
  body->setRollingFriction(btScalar(options.rolling_friction));
  body->setSpinningFriction(btScalar(options.spinning_friction));

  const double dt = options.physics.time_step;
  const int max_steps = Steps(options.max_time, dt);
  const int rest_steps = std::max(1, Steps(options.rest_time, dt));
  PlaceResult result;
  int calm = 0;
  while (result.steps < max_steps && calm < rest_steps) {
    world.Step();
    ++result.steps;
    const bool slow = body->getLinearVelocity().length() < options.rest_linear_speed &&
                      body->getAngularVelocity().length() < options.rest_angular_speed;
    calm = slow ? calm + 1 : 0;
  }
  result.at_rest = calm >= rest_steps;
  result.sim_time = result.steps * dt;
  result.X_WO_final = BodyPose(body) * frame.X_OC.inverse();
  result.p_CM = container.X_WO.inverse() * FromBt(body->getCenterOfMassPosition());

  const double hx = std::max(opening.half_extents.x(), 1e-9), hy = std::max(opening.half_extents.y(), 1e-9);
  const double x = result.p_CM.x() / hx, y = result.p_CM.y() / hy;
  const bool in_footprint = opening.round ? x * x + y * y <= 1.0 : std::abs(x) <= 1.0 && std::abs(y) <= 1.0;
  // Sits in the opening: its lowest point below the rim (an object bridging the rim rests on it, at rim
  // height) and its centre of mass not below the inner floor. A tall object standing in a shallow bowl is
  // inside even though its centre of mass is above the rim.
  const Isometry3 X_CO = container.X_WO.inverse() * result.X_WO_final;
  result.bottom_z = std::numeric_limits<double>::infinity();
  for (int i = 0; i < held.mesh.V.cols(); ++i)
    result.bottom_z = std::min(result.bottom_z, (X_CO * Vec3(held.mesh.V.col(i))).z());
  const bool in_height = result.bottom_z <= opening.rim_height - options.rim_tolerance &&
                         result.p_CM.z() >= opening.floor_height - options.floor_tolerance;
  result.in_opening = in_footprint && in_height;
  result.final_speed = body->getLinearVelocity().length();
  result.final_angular_speed = body->getAngularVelocity().length();
  result.inside = result.at_rest && result.in_opening;
  if (!result.at_rest) {
    result.reason = "not_at_rest";
  } else {
    result.reason = result.inside ? "inside" : "missed_container";
  }
  return result;
}

}  // namespace wts
