#pragma once
// Bullet physics judges for the grasp and place skills: did the grasp hold through a lift, did the released
// object come to rest inside the container? Each call builds its own Bullet world (float build, fixed
// 1/240 s steps, single-threaded, fixed insertion order) and tears it down: same inputs -> same result, no
// global state. Bullet types never appear in this header.
//
// Modelling (all in the world frame W of geometry/scene.h, z up, gravity -9.81 z):
//   * every scene object but the judged one is static: a compound of convex hulls of its convex parts;
//     a Role::Table object becomes a thick box (top face kept) because thin shapes let boxes sink;
//   * the judged object is dynamic: a compound of its convex parts about its centre of mass (principal
//     axes from the closed mesh, mass from the model);
//   * contacts by polyhedral clipping (full face-face manifolds; hulls at their true size); with it off, GJK
//     contacts on hulls shrunk by the collision margin (btConvexHullComputer);
//   * two friction directions per contact, 150 solver iterations (fewer let pinched boxes creep and slip);
//   * the released object (DropTest) has rolling and spinning resistance (DropOptions), which Bullet lacks by
//     default: without it boxes keep rocking in bowls for seconds; the lift test's object has none;
//   * the gripper pads (LiftTest) are kinematic boxes with soft (spring-damper) contacts: they collide only
//     with the judged object, and the squeeze past first contact sets the grip force.
#include <string>

#include "geometry/objects.h"
#include "geometry/scene.h"
#include "geometry/transform.h"

namespace wts {

// Robotiq 2F-85 pads. Tool frame T: z = approach direction (into the object),
// y = closing axis (pads at +-y), x = y cross z. The tool centre point (origin of T) lies midway between the
// pad centres; the pads' centres lie on the y axis of T.
struct GripperGeometry {
  double pad_length = 0.022;       // along tool x
  double pad_thickness = 0.00635;  // along tool y (closing axis)
  double pad_height = 0.0375;      // along tool z (approach)
  double max_opening = 0.085;      // stroke: largest gap between the pads' inner faces
  bool IsValid(std::string* why) const;
};

struct PhysicsOptions {
  double time_step = 1.0 / 240.0;  // s, fixed
  int solver_iterations = 150;     // the pinch between two kinematic pads needs many (<= 80 lets boxes slip)
  double margin = 0.001;           // collision margin (m); hulls are shrunk by it
  double object_friction = 0.8;    // Bullet multiplies the two bodies' coefficients
  double support_friction = 0.8;   // static scene objects
  double restitution = 0.0;
  // Polyhedral contact clipping (full face-face manifolds every step; hulls keep their true size, the margin
  // is ignored by the clipping). Off: GJK contacts, hulls shrunk by the margin.
  bool polyhedral_contacts = true;
};

struct LiftOptions {
  PhysicsOptions physics;
  double initial_opening = -1.0;  // gap between the pads' inner faces at the start; < 0 = max_opening
  bool close = true;              // false: the pads stay at initial_opening ("open fingers")
  double close_speed = 0.05;      // m/s per pad
  double squeeze = 0.0015;        // extra closing per pad after its contact (models the grip force); >= 0
  double pad_stiffness = 2e4;  // N/m: pad contacts are springs, grip ~ stiffness x squeeze (30 N); 0 = rigid
  double pad_damping = 100.0;  // N s/m
  double contact_tolerance = 0.0002;  // a pad touches when a contact point is nearer than this (m)
  double settle_time = 0.1;           // s of simulation before closing (the object settles on its support)
  double lift_height = 0.10;          // m along world +z
  double lift_time = 1.0;             // s (smooth-step profile)
  double hold_time = 0.5;             // s
  double min_rise = 0.08;             // the object must have risen this much to be "held"
  bool IsValid(std::string* why) const;
};

struct LiftResult {
  bool held = false;
  std::string reason;                            // "held", "grasp_slipped", "empty_grasp"
  Isometry3 X_WO_final = Isometry3::Identity();  // the judged object's final pose (frame O)
  double lift_distance = 0.0;                    // rise of the object's centre of mass during lift + hold (m)
  double final_gap = 0.0;                        // gap between the pads' inner faces at the end (m)
  bool touched_left = false;                     // pad at +y of T made contact while closing
  bool touched_right = false;                    // pad at -y of T
  double sim_time = 0.0;                         // simulated seconds
  int steps = 0;
};

// Throws InputError for a bad object index (or the table), invalid geometry/options, or an object without
// convex geometry. X_WT is the tool frame at the moment the pads start closing.
LiftResult LiftTest(const Scene& scene, int object_index, const Isometry3& X_WT,
                    const GripperGeometry& gripper = {}, const LiftOptions& options = {});

struct DropOptions {
  PhysicsOptions physics;
  double max_time = 3.0;            // s, time cap
  double rest_time = 0.3;           // s both speeds must stay below the thresholds
  double rest_linear_speed = 0.01;  // m/s
  double rest_angular_speed = 0.1;  // rad/s
  double floor_tolerance = 0.005;   // m below the container's inner floor still counts as inside
  double rim_tolerance = 0.005;     // m: the object's lowest point must be this far below the rim
  // Rolling and spinning resistance of the released object (Bullet's torque-limited rolling and spinning
  // friction; Bullet combines them with the other body's friction: combined = r_obj * mu_other). Bullet has
  // none by default, and without it a box in a bowl (a compound of flat convex sectors) keeps rocking and
  // spinning for seconds after it has landed. m (lever arm); 0 turns it off.
  double rolling_friction = 0.005;
  double spinning_friction = 0.005;
  bool IsValid(std::string* why) const;
};

struct PlaceResult {
  bool inside = false;
  std::string reason;  // "inside", "missed_container", "not_at_rest"
  bool at_rest = false;
  Isometry3 X_WO_final = Isometry3::Identity();  // the held object's final pose (frame O)
  Vec3 p_CM = Vec3::Zero();                      // its final centre of mass in the container's frame O
  double bottom_z = 0.0;                         // its final lowest point, z in the container's frame O
  bool in_opening = false;   // its final pose is inside the opening (what `inside` needs besides at_rest)
  double final_speed = 0.0;  // m/s, its centre of mass at the last step
  double final_angular_speed = 0.0;  // rad/s
  double sim_time = 0.0;
  int steps = 0;
};

// The judges' final state as one JSON object, for the episode lines: lift {"reason", "lift_distance",
// "final_gap", "sim_time"}; drop {"reason", "in_opening", "final_speed", "final_angular_speed", "sim_time"}.
std::string ToJson(const LiftResult& r);
std::string ToJson(const PlaceResult& r);

// `held` is released (zero velocity) at X_WO_release into the static scene. Throws InputError for a bad
// index, a container without an opening, invalid options or an object without convex geometry.
PlaceResult DropTest(const Scene& scene, int container_index, const ObjectModel& held,
                     const Isometry3& X_WO_release, const DropOptions& options = {});

}  // namespace wts
