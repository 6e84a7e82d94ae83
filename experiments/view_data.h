#pragma once
// The data JSON of the `wts view` page (docs/cli.md, "wts view"), built from wts types: the true scene's
// meshes in W, the segmented cloud, cuboids, occupied voxels, the robot (its collision shapes per link and
// the world pose of every link for each static configuration and each frame of a track), cameras with their
// PNG images, the first contact of a failure. Bulk arrays are {"dtype": "f32"|"u32"|"u8", "shape": [..],
// "b64": base64 of the little-endian array}; poses are 4x4 row-major (16 numbers).
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <octomap/OcTree.h>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "geometry/camera.h"
#include "geometry/scene.h"
#include "perception/cuboid.h"
#include "perception/point_cloud.h"
#include "robot/collision.h"
#include "robot/robot_model.h"

namespace wts::cli {

using ViewJson = nlohmann::ordered_json;

// RFC 4648 base64 with padding.
std::string Base64(const void* data, size_t bytes);
// Typed arrays; values.size() must be the product of shape (InternalError otherwise).
ViewJson F32Array(const std::vector<float>& values, const std::vector<size_t>& shape);
ViewJson U32Array(const std::vector<uint32_t>& values, const std::vector<size_t>& shape);
ViewJson U8Array(const std::vector<uint8_t>& values, const std::vector<size_t>& shape);
// X as 16 numbers, row-major, rounded to 1e-6.
ViewJson PoseNumbers(const Isometry3& X);

// One mesh per scene object, X_WO applied: name, role, vertices f32 [n,3], faces u32 [m,3].
ViewJson ViewMeshes(const Scene& scene);
// positions f32 [n,3], labels u8 [n] (the Role codes).
ViewJson ViewCloud(const SegmentedCloud& cloud);
// pose, half_extents, label, segment, unseen (segment 0: a region the head camera could not see).
ViewJson ViewCuboids(const std::vector<Cuboid>& cuboids);
// The occupied leaves as cubes of the tree's resolution (a pruned leaf expanded into them): size, centers.
ViewJson ViewVoxels(const octomap::OcTree& tree);

// A static configuration of the robot and an animation of it.
struct ViewPose {
  std::string name;                                     // "home", "start", "run 0 start", ...
  std::string kind;                                     // "home" | "chosen" | "candidate"
  double p = std::numeric_limits<double>::quiet_NaN();  // NaN: null
  Eigen::VectorXd q;
};
struct ViewTrack {
  std::string name;  // "path" | "skill"
  std::vector<Eigen::VectorXd> frames;
};
// name, links (every link with its collision shapes), poses and tracks as world poses of every link (FK of
// `model`, whose X_WB places the robot). Throws InputError for a configuration of the wrong size.
ViewJson ViewRobot(const RobotModel& model, const std::vector<ViewPose>& poses,
                   const std::vector<ViewTrack>& tracks);
// `path` resampled to `frames` configurations evenly spaced along its joint-space length (the waypoints
// themselves when it already has that many or more, or fewer than two).
std::vector<Eigen::VectorXd> ResamplePath(const std::vector<Eigen::VectorXd>& path, size_t frames);

struct ViewImage {
  std::string name;  // "depth" | "segments"
  std::string png;   // the PNG file's bytes
};
ViewJson ViewCamera(const std::string& name, const Isometry3& X_WC, const CameraIntrinsics& K,
                    const std::vector<ViewImage>& images);

// {"link", "object", "self"}, or null when the contact names no link.
ViewJson ViewContact(const Contact& contact);
// The contact a failure reason names ("path_collision:<link>:<object>", "skill_collision:...",
// "self_collision:<link>:<link>"); empty names for any other reason.
Contact ContactOfReason(const std::string& reason);

}  // namespace wts::cli
