#pragma once
// The two structures of the paper's environments 3-6: an open drawer pulled out of a cabinet (the target on
// its floor) and a shelf unit (boards, the target on one of them). Each is one SceneObject of Role::Structure
// whose convex parts are its boards (one box each), plus the support surfaces it offers.
//
// Structure frame D: origin at the centre of the footprint on the surface it stands on, z up, x pointing from
// the open front toward the back. A structure facing the robot has its -x axis pointing at the robot.
#include <vector>

#include "core/rng.h"
#include "geometry/scene.h"

namespace wts {

// The boards of MakeDrawer, in the order of StructureModel::model.parts.
enum DrawerBoard : int {
  kDrawerFloor = 0,
  kDrawerFront,
  kDrawerBack,
  kDrawerLeft,
  kDrawerRight,  // the drawer box
  kCabinetLeft,
  kCabinetRight,
  kCabinetBack,
  kCabinetTop,
  kCabinetFrontPanel,  // the carcass
  kDrawerBoards
};

struct StructureModel {
  ObjectModel model;              // mesh = union of the boards; parts = the boards
  std::vector<Support> supports;  // in frame D (X_WS holds X_DS); object index unset
  std::vector<int> interior;      // indices into supports of the inside surfaces (drawer floor, shelf levels)
  Eigen::Vector2d footprint_half{0, 0};  // outer half size (x, y) in D
};

// Interior sizes are drawn so an object with footprint radius `fit_radius` fits: in the open drawer with
// `side_room` of width beside it (and standing up to covered_reach, a fraction, into the part still in the
// cabinet), on a shelf board with room for a gripper (`headroom` above it, fit_height
// being its height). A drawer's cabinet top reaches forward over a fraction drawn from [overhang_min,
// overhang_max] of the pulled-out part (0, 0: flush, and no draw).
StructureModel MakeDrawer(Rng& rng, double fit_radius, double side_room, double covered_reach,
                          double overhang_min = 0.0, double overhang_max = 0.0);
StructureModel MakeShelf(Rng& rng, double fit_radius, double fit_height, double headroom);

}  // namespace wts
