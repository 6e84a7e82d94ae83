#pragma once
// A recorded observation: what a real robot's cameras give, as files, so that the method can run on sensor
// data (`wts start`) and a simulated observation can be written out in the same form (`wts scene
// --export-observation`, `wts demo --export-observation`). Format "wts-observation-1", a folder holding
// observation.json and the images it names (docs/observations.md has the full description and a sample):
//
//   {"format": "wts-observation-1",
//    "frame": "base",                  the frame F of every pose below: "base" (the robot's base link) or any
//                                      other name, which then needs "base_pose" (X_FB, the base in F)
//    "robot": "sawyer",                optional: checked against the robot the command runs with
//    "task": "grasp",                  optional: grasp | place
//    "q": [...],                       optional: the robot's joint values when the images were taken
//    "cameras": [{"name": "head",
//                 "depth": "head_depth.png", "depth_scale": 0.001,
//                 "segments": "head_segments.png",
//                 "intrinsics": {"width", "height", "fx", "fy", "cx", "cy"},
//                 "pose": {"xyz": [...], "rotation": [[...], [...], [...]]}}, ...],
//    "segments": [{"id": 1, "role": "table"}, {"id": 2, "role": "target"}, {"id": 3, "role": "obstacle"}]}
//
// Depth is z-depth along the optical axis (what depth cameras give), 0 = no return: a 16-bit PNG or a .npy
// array (float32/float64, or integers), multiplied by depth_scale (metres per unit; default 0.001 for
// integer images, 1 for float ones). Segments: a 16-bit grayscale PNG or an integer .npy of segment ids, 0 =
// no segment; every id in an image must be listed in "segments" with its role (table, target, obstacle or
// structure). Intrinsics are OpenCV's (ROS camera_info K: the first pixel's centre at (0, 0)); the pose is
// the optical frame (z forward, x right, y down) in F, as a row-major rotation or "quaternion_xyzw". The
// first camera is the one whose top border marks unseen space above a cut-off object (the head camera,
// perception/observation.h UnseenOptions).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/scene.h"
#include "perception/observation.h"

namespace wts {

inline constexpr const char* kObservationFormat = "wts-observation-1";

struct RecordedObservation {
  std::string frame = "base";              // the frame F of every pose
  Isometry3 X_FB = Isometry3::Identity();  // the robot's base in F
  std::string robot;                       // "" = not recorded
  std::optional<Task> task;                // not recorded = nullopt
  Eigen::VectorXd q;                       // empty = not recorded
  std::vector<CameraView> views;           // camera (X_WC = X_FC) and image (depth, segment ids)
  std::vector<SegmentInfo> segments;       // segment id s > 0 is segments[s - 1]; only the role is used
};

// Reads DIR/observation.json and its images. Throws InputError naming the file and the JSON path or pixel
// of anything wrong (a missing or unknown field, an image whose size is not the intrinsics', a depth that is
// negative or not finite, a segment id that is not listed, a rotation that is not one), IoError for a file
// that cannot be read.
RecordedObservation ReadRecordedObservation(const std::filesystem::path& dir);

// Writes `observation` into DIR (created) in the format above, losslessly: depth as float32 .npy in metres,
// segments as 16-bit PNG, intrinsics and poses with round-trip precision, so that ReadRecordedObservation
// returns the same images, cameras and segment roles. Each file is written atomically; observation.json last.
void WriteRecordedObservation(const std::filesystem::path& dir, const RecordedObservation& observation);

}  // namespace wts
