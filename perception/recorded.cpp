#include "perception/recorded.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>

#include <Eigen/Geometry>

#include "core/error.h"
#include "core/file_io.h"
#include "geometry/json_io.h"
#include "perception/image_io.h"
#include "perception/npy_io.h"

namespace wts {
namespace {

namespace fs = std::filesystem;

constexpr int kMaxSegmentId = 65535;

// The file an image field names, inside DIR (no absolute paths, no "..": the folder is self-contained).
fs::path ImageFile(const fs::path& dir, const JsonReader& r, const Json& j, const std::string& path) {
  const std::string name = r.String(j, path);
  const fs::path p(name);
  if (name.empty() || p.is_absolute() || name.find("..") != std::string::npos)
    r.Fail(path, "'" + name + "' is not a file name inside the observation folder");
  return dir / p;
}

bool HasSuffix(const fs::path& file, const char* suffix) {
  return file.extension() == suffix;
}

// An image file as values, (H * W) row-major, with its size; integer() says whether it holds integers.
struct Pixels {
  int width = 0, height = 0;
  bool integer = true;
  std::vector<double> values;
};

Pixels ReadPixels(const fs::path& file, const JsonReader& r, const std::string& path) {
  Pixels out;
  if (HasSuffix(file, ".png")) {
    const std::vector<uint16_t> p = ReadPng16(file, &out.width, &out.height);
    out.values.assign(p.begin(), p.end());
  } else if (HasSuffix(file, ".npy")) {
    NpyImage n = ReadNpyImage(file);
    out.width = n.width;
    out.height = n.height;
    out.integer = n.IsInteger();
    out.values = std::move(n.values);
  } else {
    r.Fail(path, "'" + file.filename().string() + "': expected a .png or .npy image");
  }
  return out;
}

// Intrinsics as OpenCV gives them (the first pixel's centre at (0, 0)); the project's pixel (u, v) centre is
// at (u + 0.5, v + 0.5) (geometry/camera.h), so its principal point is OpenCV's + 0.5.
CameraIntrinsics ReadIntrinsics(const JsonReader& r, const Json& j, const std::string& path) {
  CameraIntrinsics K;
  K.width = r.Int(r.At(j, "width", path), path + ".width", 1, 65535);
  K.height = r.Int(r.At(j, "height", path), path + ".height", 1, 65535);
  K.fx = r.Number(r.At(j, "fx", path), path + ".fx");
  K.fy = r.Number(r.At(j, "fy", path), path + ".fy");
  K.cx = r.Number(r.At(j, "cx", path), path + ".cx") + 0.5;
  K.cy = r.Number(r.At(j, "cy", path), path + ".cy") + 0.5;
  std::string why;
  if (!(K.fx > 0 && K.fy > 0)) r.Fail(path, "fx and fy must be > 0");
  if (!K.IsValid(&why)) r.Fail(path, why);
  return K;
}

Isometry3 ReadPose(const JsonReader& r, const Json& j, const std::string& path) {
  if (j.is_object() && j.contains("quaternion_xyzw")) {
    if (j.contains("rotation")) r.Fail(path, "give rotation or quaternion_xyzw, not both");
    const Eigen::VectorXd t = r.Coordinates(r.At(j, "xyz", path), 3, path + ".xyz");
    const Eigen::VectorXd q = r.Numbers(j.at("quaternion_xyzw"), 4, path + ".quaternion_xyzw");
    if (std::abs(q.norm() - 1.0) > 1e-3) r.Fail(path + ".quaternion_xyzw", "not a unit quaternion");
    const Eigen::Quaterniond Q(q[3], q[0], q[1], q[2]);
    return MakePose(Vec3(t), Q.normalized().toRotationMatrix());
  }
  return r.Pose(j, path);
}

Json IntrinsicsJson(const CameraIntrinsics& K) {
  return Json{{"width", K.width}, {"height", K.height}, {"fx", K.fx},
              {"fy", K.fy},       {"cx", K.cx - 0.5},   {"cy", K.cy - 0.5}};
}

}  // namespace

RecordedObservation ReadRecordedObservation(const fs::path& dir) {
  const fs::path file = dir / "observation.json";
  if (!fs::is_regular_file(file))
    throw InputError(dir.string() + ": no observation.json (not a recorded observation folder)");
  const JsonReader r{file.string()};
  Json root;
  try {
    root = Json::parse(ReadFile(file));
  } catch (const Json::parse_error& e) {
    throw InputError(file.string() + ": not JSON: " + e.what());
  }
  if (!root.is_object()) r.Fail("$", "expected an object");
  for (const auto& [key, unused] : root.items()) {
    static const char* known[] = {"format", "frame", "base_pose", "robot",
                                  "task",   "q",     "cameras",   "segments"};
    if (std::find(std::begin(known), std::end(known), key) == std::end(known))
      r.Fail("$." + key,
             "unknown field (expected format, frame, base_pose, robot, task, q, cameras, segments)");
  }
  const std::string format = r.String(r.At(root, "format", "$"), "$.format");
  if (format != kObservationFormat) r.Fail("$.format", "'" + format + "' is not " + kObservationFormat);

  RecordedObservation obs;
  obs.frame = r.String(r.At(root, "frame", "$"), "$.frame");
  if (obs.frame.empty()) r.Fail("$.frame", "empty");
  if (root.contains("base_pose")) {
    obs.X_FB = ReadPose(r, root.at("base_pose"), "$.base_pose");
  } else if (obs.frame != "base") {
    r.Fail("$.base_pose", "missing (needed when frame is not 'base')");
  }
  if (root.contains("robot")) obs.robot = r.String(root.at("robot"), "$.robot");
  if (root.contains("task")) {
    const std::string task = r.String(root.at("task"), "$.task");
    if (task != "grasp" && task != "place") r.Fail("$.task", "'" + task + "' is not grasp or place");
    obs.task = ParseTask(task);
  }
  if (root.contains("q")) {
    const Json& q = root.at("q");
    if (!q.is_array() || q.empty() || q.size() > 64) r.Fail("$.q", "expected 1..64 joint values");
    obs.q = r.Numbers(q, static_cast<int>(q.size()), "$.q");
  }

  // The segment table: id -> role.
  const Json& segments = r.At(root, "segments", "$");
  if (!segments.is_array() || segments.empty()) r.Fail("$.segments", "expected a non-empty array");
  std::map<int, Role> roles;
  for (size_t i = 0; i < segments.size(); ++i) {
    const std::string path = "$.segments[" + std::to_string(i) + "]";
    const int id = r.Int(r.At(segments[i], "id", path), path + ".id", 1, kMaxSegmentId);
    if (!roles.emplace(id, r.RoleAt(r.At(segments[i], "role", path), path + ".role")).second)
      r.Fail(path + ".id", "segment " + std::to_string(id) + " listed twice");
  }
  obs.segments.resize(static_cast<size_t>(roles.rbegin()->first));
  for (const auto& [id, role] : roles) obs.segments[static_cast<size_t>(id - 1)].role = role;

  const Json& cameras = r.At(root, "cameras", "$");
  if (!cameras.is_array() || cameras.empty() || cameras.size() > 16)
    r.Fail("$.cameras", "expected 1..16 cameras");
  for (size_t c = 0; c < cameras.size(); ++c) {
    const std::string path = "$.cameras[" + std::to_string(c) + "]";
    const Json& cam = cameras[c];
    CameraView view;
    view.camera.name = r.String(r.At(cam, "name", path), path + ".name");
    view.camera.K = ReadIntrinsics(r, r.At(cam, "intrinsics", path), path + ".intrinsics");
    view.camera.X_WC = ReadPose(r, r.At(cam, "pose", path), path + ".pose");
    const CameraIntrinsics& K = view.camera.K;

    const fs::path depth_file = ImageFile(dir, r, r.At(cam, "depth", path), path + ".depth");
    const Pixels depth = ReadPixels(depth_file, r, path + ".depth");
    double scale = depth.integer ? 0.001 : 1.0;
    if (cam.contains("depth_scale")) {
      scale = r.Number(cam.at("depth_scale"), path + ".depth_scale");
      if (!(scale > 0 && scale <= 1000))
        r.Fail(path + ".depth_scale", "must be in (0, 1000] metres per unit");
    }
    const fs::path seg_file = ImageFile(dir, r, r.At(cam, "segments", path), path + ".segments");
    const Pixels seg = ReadPixels(seg_file, r, path + ".segments");
    for (const auto& [f, p] : {std::pair{&depth_file, &depth}, std::pair{&seg_file, &seg}}) {
      if (p->width != K.width || p->height != K.height)
        throw InputError(f->string() + ": " + std::to_string(p->width) + " x " + std::to_string(p->height) +
                         " pixels, but " + file.string() + " " + path + ".intrinsics says " +
                         std::to_string(K.width) + " x " + std::to_string(K.height));
    }
    if (!seg.integer) throw InputError(seg_file.string() + ": segment ids must be integers (a float array)");

    DepthImage& image = view.image;
    image.Resize(K.width, K.height);
    for (size_t i = 0; i < depth.values.size(); ++i) {
      const double d = depth.values[i] * scale;
      if (!std::isfinite(d) || d < 0 || d > 1000)
        throw InputError(depth_file.string() + ": pixel (" + std::to_string(i % K.width) + ", " +
                         std::to_string(i / K.width) + "): depth " + std::to_string(d) +
                         " m is not in [0, 1000] (0 = no return)");
      // float32 depth is stored as is: a float image times 1 is exact.
      image.depth[i] = static_cast<float>(d);
      const double s = seg.values[i];
      if (s < 0 || s > kMaxSegmentId)
        throw InputError(seg_file.string() + ": pixel (" + std::to_string(i % K.width) + ", " +
                         std::to_string(i / K.width) + "): segment id " + std::to_string(s) +
                         " is not in 0..65535");
      const int id = static_cast<int>(s);
      if (id > 0 && !roles.count(id))
        throw InputError(seg_file.string() + ": pixel (" + std::to_string(i % K.width) + ", " +
                         std::to_string(i / K.width) + "): segment id " + std::to_string(id) +
                         " is not listed in " + file.string() + " $.segments");
      image.segment[i] = static_cast<uint16_t>(id);
      image.cos_incidence[i] = 1.0f;  // not measured; the noise models that read it have already run
    }
    obs.views.push_back(std::move(view));
  }
  return obs;
}

void WriteRecordedObservation(const fs::path& dir, const RecordedObservation& obs) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw IoError(dir.string() + ": cannot create folder" + (ec ? ": " + ec.message() : ""));
  Json root{{"format", kObservationFormat}, {"frame", obs.frame}};
  if (obs.frame != "base" || !obs.X_FB.isApprox(Isometry3::Identity(), 0.0))
    root["base_pose"] = PoseJson(obs.X_FB);
  if (!obs.robot.empty()) root["robot"] = obs.robot;
  if (obs.task) root["task"] = ToString(*obs.task);
  if (obs.q.size() > 0) root["q"] = std::vector<double>(obs.q.data(), obs.q.data() + obs.q.size());
  Json cameras = Json::array();
  for (size_t c = 0; c < obs.views.size(); ++c) {
    const CameraView& v = obs.views[c];
    // File names from the camera's name when it is a plain word and not taken, else its index.
    const std::string& name = v.camera.name;
    bool plain = !name.empty() && name.size() <= 32;
    for (const char ch : name) plain = plain && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_');
    for (size_t k = 0; k < c; ++k) plain = plain && obs.views[k].camera.name != name;
    const std::string stem = plain ? name : "camera" + std::to_string(c);
    const std::string depth = stem + "_depth.npy", segments = stem + "_segments.png";
    WriteNpyFloat32(dir / depth, v.image.width, v.image.height, v.image.depth);
    WritePng16(dir / segments, v.image.width, v.image.height, v.image.segment);
    cameras.push_back(Json{{"name", v.camera.name},
                           {"depth", depth},
                           {"depth_scale", 1.0},
                           {"segments", segments},
                           {"intrinsics", IntrinsicsJson(v.camera.K)},
                           {"pose", PoseJson(v.camera.X_WC)}});
  }
  root["cameras"] = cameras;
  Json segments = Json::array();
  for (size_t i = 0; i < obs.segments.size(); ++i)
    segments.push_back(Json{{"id", i + 1}, {"role", ToString(obs.segments[i].role)}});
  root["segments"] = segments;
  // One line per field, camera and segment: short enough to read, exact (doubles round-trip).
  std::string text = "{";
  bool first = true;
  for (const auto& [key, value] : root.items()) {
    text += std::string(first ? "\n " : ",\n ") + Json(key).dump() + ": ";
    first = false;
    if (!value.is_array() || key == "q") {
      text += value.dump();
      continue;
    }
    text += "[";
    for (size_t i = 0; i < value.size(); ++i) text += (i ? ",\n  " : "\n  ") + value[i].dump();
    text += "\n ]";
  }
  WriteFileAtomic(dir / "observation.json", text + "\n}\n");
}

}  // namespace wts
