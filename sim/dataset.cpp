// The rollout dataset format on HDF5 (see dataset.h).
#include "sim/dataset.h"

#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <optional>
#include <set>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"
#include "core/rng.h"
#include "sim/content_hash.h"
#include "sim/hdf5_io.h"

namespace wts {
namespace fs = std::filesystem;
using namespace hdf5;  // the format is written in terms of the HDF5 wrappers
namespace {

// ---- writing ----------------------------------------------------------------------------------------

static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "points are stored as a flat (N, 3) array");

void WritePoints(hid_t group, const Site& site, const char* name,
                 const std::vector<Eigen::Vector3f>& points) {
  WriteDataset(group, site.At(name), H5T_NATIVE_FLOAT, H5T_IEEE_F32LE, {points.size(), 3}, points.data());
}

void WriteCuboids(hid_t group, const Site& site, const std::vector<Cuboid>& cuboids) {
  const hsize_t c = cuboids.size();
  std::vector<double> centre, rotation, half_extents;
  std::vector<uint8_t> label;
  std::vector<int32_t> segment;
  for (const Cuboid& b : cuboids) {
    const Mat3 R_WB = b.X_WB.linear();
    for (int i = 0; i < 3; ++i) {
      centre.push_back(b.X_WB.translation()[i]);
      half_extents.push_back(b.half_extents[i]);
      for (int j = 0; j < 3; ++j) rotation.push_back(R_WB(i, j));  // row-major
    }
    label.push_back(static_cast<uint8_t>(b.label));
    segment.push_back(b.segment);
  }
  WriteDataset(group, site.At("cuboid_centre"), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {c, 3}, centre.data());
  WriteDataset(group, site.At("cuboid_rotation"), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {c, 3, 3},
               rotation.data());
  WriteDataset(group, site.At("cuboid_half_extents"), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {c, 3},
               half_extents.data());
  WriteDataset(group, site.At("cuboid_label"), H5T_NATIVE_UINT8, H5T_STD_U8LE, {c}, label.data());
  WriteDataset(group, site.At("cuboid_segment"), H5T_NATIVE_INT32, H5T_STD_I32LE, {c}, segment.data());
}

// q is (S, nq) with nq = the header's; unvalidated test writes take it from the samples.
void WriteSamples(hid_t group, const Site& site, const std::vector<Sample>& samples, Eigen::Index nq) {
  const hsize_t s = samples.size();
  for (const Sample& sample : samples)
    if (sample.q.size() != nq) site.At("q").Fail("rows of different sizes");  // only reachable unvalidated
  std::vector<double> q;
  std::vector<int8_t> label;
  std::vector<std::string> reason;
  for (const Sample& sample : samples) {
    q.insert(q.end(), sample.q.data(), sample.q.data() + sample.q.size());
    label.push_back(static_cast<int8_t>(sample.label));
    reason.push_back(sample.reason);
  }
  WriteDataset(group, site.At("q"), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {s, static_cast<hsize_t>(nq)},
               q.data());
  WriteDataset(group, site.At("label"), H5T_NATIVE_INT8, H5T_STD_I8LE, {s}, label.data());
  size_t width = 1;
  const std::vector<char> reasons = FixedStringRows(reason, &width);
  Handle type = FixedStringType(site, width);
  WriteDataset(group, site.At("reason"), type.get(), type.get(), {s}, reasons.data());
}

// ---- reading ----------------------------------------------------------------------------------------

// The root attributes, checked (nq is read before joint_names, whose count it gives).
DatasetHeader ReadHeader(hid_t file, const Site& root) {
  DatasetHeader h;
  h.format = ReadStringAttribute(file, root, "format");
  if (h.format != kDatasetFormat)
    root.At("@format").Fail("format '" + h.format + "', expected '" + kDatasetFormat + "'");
  h.skill = ReadStringAttribute(file, root, "skill");
  if (!IsSkillName(h.skill))
    root.At("@skill").Fail("skill '" + Excerpt(h.skill) + "': expected grasp or place");
  h.robot = ReadStringAttribute(file, root, "robot");
  h.nq = ReadScalarAttribute<int32_t>(file, root, "nq", H5T_NATIVE_INT32);
  if (h.nq <= 0) root.At("@nq").Fail("nq " + std::to_string(h.nq) + " must be positive");
  h.joint_names = ReadStringsAttribute(file, root, "joint_names", static_cast<hsize_t>(h.nq));
  h.settings_json = ReadStringAttribute(file, root, "settings_json");
  if (!IsJsonObject(h.settings_json))
    root.At("@settings_json").Fail("'" + Excerpt(h.settings_json) + "' is not a JSON object");
  std::string why;
  if (!h.IsValid(&why)) root.Fail(why);
  return h;
}

void WriteHeader(hid_t file, const Site& root, const DatasetHeader& h) {
  WriteStringAttribute(file, root, "format", h.format);
  WriteStringAttribute(file, root, "skill", h.skill);
  WriteStringAttribute(file, root, "robot", h.robot);
  WriteScalarAttribute<int32_t>(file, root, "nq", H5T_NATIVE_INT32, H5T_STD_I32LE, h.nq);
  WriteStringsAttribute(file, root, "joint_names", h.joint_names);
  WriteStringAttribute(file, root, "settings_json", h.settings_json);
}

// The first header field that differs, "" if none.
std::string HeaderDifference(const DatasetHeader& a, const DatasetHeader& b) {
  if (a.format != b.format) return "format";
  if (a.skill != b.skill) return "skill";
  if (a.robot != b.robot) return "robot";
  if (a.nq != b.nq) return "nq";
  if (a.joint_names != b.joint_names) return "joint_names";
  if (a.settings_json != b.settings_json) return "settings_json";
  return "";
}

}  // namespace

// ---- validation -------------------------------------------------------------------------------------

bool DatasetHeader::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (format != kDatasetFormat) return fail("format '" + format + "', expected '" + kDatasetFormat + "'");
  if (!IsSkillName(skill)) return fail("skill '" + Excerpt(skill) + "': expected grasp or place");
  if (robot.empty()) return fail("robot is empty");
  if (nq <= 0) return fail("nq " + std::to_string(nq) + " must be positive");
  if (joint_names.size() != static_cast<size_t>(nq))
    return fail(std::to_string(joint_names.size()) + " joint names for nq " + std::to_string(nq));
  if (!IsJsonObject(settings_json))
    return fail("settings_json '" + Excerpt(settings_json) + "' is not a JSON object");
  return true;
}

std::string SceneGroupPath(int index) {
  char name[32];
  std::snprintf(name, sizeof name, "/scenes/%06d", index);
  return name;
}

bool IsValidRecord(const SceneRecord& record, int nq, int index, std::string* why) {
  const std::string group = SceneGroupPath(index);
  auto fail = [&](const std::string& field, const std::string& m) {
    if (why) *why = group + (field.empty() ? "" : "/" + field) + ": " + m;
    return false;
  };
  if (record.env < 1 || record.env > 6)
    return fail("@env", "env " + std::to_string(record.env) + " not in 1..6");
  if (record.task != Task::Grasp && record.task != Task::Place) return fail("@task", "unknown task");
  const std::pair<const char*, const std::vector<Eigen::Vector3f>*> clouds[] = {
      {"target_points", &record.target_points}, {"obstacle_points", &record.obstacle_points}};
  for (const auto& [name, points] : clouds)
    for (size_t i = 0; i < points->size(); ++i)
      if (!(*points)[i].allFinite()) return fail(name, "row " + std::to_string(i) + " not finite");
  for (size_t i = 0; i < record.cuboids.size(); ++i) {
    const Cuboid& b = record.cuboids[i];
    if (!b.X_WB.matrix().allFinite() || !b.half_extents.allFinite())
      return fail("cuboid_centre", "cuboid " + std::to_string(i) + " not finite");
    if (static_cast<uint8_t>(b.label) > static_cast<uint8_t>(Role::Structure))
      return fail("cuboid_label", "cuboid " + std::to_string(i) + ": unknown role");
  }
  for (size_t i = 0; i < record.samples.size(); ++i) {
    const Sample& s = record.samples[i];
    const std::string row = "row " + std::to_string(i) + ": ";
    if (s.q.size() != nq)
      return fail("q", row + std::to_string(s.q.size()) + " values, expected nq = " + std::to_string(nq));
    if (!s.q.allFinite()) return fail("q", row + "not finite");
    if (s.label != 0 && s.label != 1)
      return fail("label", row + "label " + std::to_string(s.label) + " not 0 or 1");
  }
  return true;
}

// ---- fingerprints -----------------------------------------------------------------------------------

uint64_t Fingerprint(const DatasetHeader& header) {
  ContentHasher h(0x6865616465720001ull);
  h.Add(header.format);
  h.Add(header.skill);
  h.Add(header.robot);
  h.Add(static_cast<uint64_t>(header.nq));
  h.Add(static_cast<uint64_t>(header.joint_names.size()));
  for (const auto& name : header.joint_names) h.Add(name);
  h.Add(header.settings_json);
  return h.value();
}

uint64_t Fingerprint(const SceneRecord& record) {
  ContentHasher h(0x7363656e65000001ull);
  h.Add(record.scene_seed);
  h.Add(static_cast<uint64_t>(record.env));
  h.Add(static_cast<uint64_t>(record.task));
  h.Add(record.target_points);
  h.Add(record.obstacle_points);
  h.Add(static_cast<uint64_t>(record.cuboids.size()));
  for (const Cuboid& b : record.cuboids) {
    for (int i = 0; i < 3; ++i) h.Add(b.X_WB.translation()[i]);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) h.Add(b.X_WB.linear()(i, j));
    for (int i = 0; i < 3; ++i) h.Add(b.half_extents[i]);
    h.Add(static_cast<uint64_t>(b.label));
    h.Add(static_cast<uint64_t>(static_cast<int64_t>(b.segment)));
  }
  h.Add(static_cast<uint64_t>(record.samples.size()));
  for (const Sample& s : record.samples) {
    h.Add(static_cast<uint64_t>(s.q.size()));
    for (Eigen::Index i = 0; i < s.q.size(); ++i) h.Add(s.q[i]);
    h.Add(static_cast<uint64_t>(static_cast<int64_t>(s.label)));
    h.Add(s.reason);
  }
  return h.value();
}

uint64_t Fingerprint(const DatasetHeader& header, const std::vector<SceneRecord>& scenes) {
  ContentHasher h(Fingerprint(header));
  h.Add(static_cast<uint64_t>(scenes.size()));
  for (const SceneRecord& record : scenes) h.Add(Fingerprint(record));
  return h.value();
}

uint64_t DatasetFingerprint(const fs::path& file) {
  const DatasetReader reader(file);
  std::vector<SceneRecord> scenes;
  scenes.reserve(reader.NumScenes());
  for (int i = 0; i < reader.NumScenes(); ++i) scenes.push_back(reader.ReadScene(i));
  return Fingerprint(reader.header(), scenes);
}

// ---- reading a scene group --------------------------------------------------------------------------
namespace {

// What a scene group's "checksum" attribute holds: the run's header (its settings included), the scene's
// index and its content, so that a scene changed on disk, moved to another index or taken from another run
// does not match.
uint64_t SceneChecksum(const DatasetHeader& header, int index, const SceneRecord& record) {
  ContentHasher h(Fingerprint(header));
  h.Add(static_cast<uint64_t>(static_cast<int64_t>(index)));
  h.Add(Fingerprint(record));
  return h.value();
}

void ReadClouds(hid_t g, const Site& site, SceneRecord* record) {
  hsize_t rows = 0;
  const std::pair<const char*, std::vector<Eigen::Vector3f>*> clouds[] = {
      {"target_points", &record->target_points}, {"obstacle_points", &record->obstacle_points}};
  for (const auto& [cloud, points] : clouds) {
    const std::vector<float> flat = ReadRows<float>(g, site, cloud, H5T_NATIVE_FLOAT, {3}, "(N, 3)", &rows);
    points->resize(rows);
    for (hsize_t i = 0; i < rows; ++i)
      (*points)[i] = Eigen::Vector3f(flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]);
  }
}

std::vector<Cuboid> ReadCuboids(hid_t g, const Site& site) {
  hsize_t c = 0, rows = 0;
  const auto centre = ReadRows<double>(g, site, "cuboid_centre", H5T_NATIVE_DOUBLE, {3}, "(C, 3)", &c);
  const std::string c3 = "(" + std::to_string(c) + ", 3";
  const auto rotation =
      ReadRows<double>(g, site, "cuboid_rotation", H5T_NATIVE_DOUBLE, {3, 3}, c3 + ", 3)", &rows);
  const auto half = ReadRows<double>(g, site, "cuboid_half_extents", H5T_NATIVE_DOUBLE, {3}, c3 + ")", &rows);
  const auto label = ReadRows<uint8_t>(g, site, "cuboid_label", H5T_NATIVE_UINT8, {}, "(C)", &rows);
  const auto segment = ReadRows<int32_t>(g, site, "cuboid_segment", H5T_NATIVE_INT32, {}, "(C)", &rows);
  const std::pair<const char*, size_t> cuboid_sizes[] = {{"cuboid_rotation", rotation.size() / 9},
                                                         {"cuboid_half_extents", half.size() / 3},
                                                         {"cuboid_label", label.size()},
                                                         {"cuboid_segment", segment.size()}};
  for (const auto& [dataset, n] : cuboid_sizes)
    if (n != c)
      site.At(dataset).Fail(std::to_string(n) + " rows, expected " + std::to_string(c) + " (cuboid_centre)");
  std::vector<Cuboid> cuboids(c);
  for (hsize_t k = 0; k < c; ++k) {
    Cuboid& b = cuboids[k];
    Mat3 R_WB;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) R_WB(i, j) = rotation[9 * k + 3 * i + j];
    b.X_WB = MakePose(Vec3(centre[3 * k], centre[3 * k + 1], centre[3 * k + 2]), R_WB);
    b.half_extents = Vec3(half[3 * k], half[3 * k + 1], half[3 * k + 2]);
    if (label[k] > static_cast<uint8_t>(Role::Structure))
      site.At("cuboid_label").Fail("row " + std::to_string(k) + ": unknown role " + std::to_string(label[k]));
    b.label = static_cast<Role>(label[k]);
    b.segment = segment[k];
  }
  return cuboids;
}

std::vector<Sample> ReadSamples(hid_t g, const Site& site, hsize_t nq) {
  hsize_t s = 0, rows = 0;
  const auto q =
      ReadRows<double>(g, site, "q", H5T_NATIVE_DOUBLE, {nq}, "(S, " + std::to_string(nq) + ")", &s);
  const auto labels = ReadRows<int8_t>(g, site, "label", H5T_NATIVE_INT8, {},
                                       "(" + std::to_string(s) + ") (one per q)", &rows);
  if (rows != s)
    site.At("label").Fail(std::to_string(rows) + " labels for " + std::to_string(s) + " rows of q");
  const std::vector<std::string> reasons = ReadStringRows(g, site, "reason", s);
  std::vector<Sample> samples(s);
  for (hsize_t i = 0; i < s; ++i) {
    Sample& sample = samples[i];
    sample.q = Eigen::Map<const Eigen::VectorXd>(q.data() + i * nq, static_cast<Eigen::Index>(nq));
    sample.label = labels[i];
    sample.reason = reasons[i];
  }
  return samples;
}

// Reads and validates (IsValidRecord) the complete scene group `index` of `scenes` in `file`; *checksum is
// its "checksum" attribute if it has one.
SceneRecord ReadSceneGroup(hid_t scenes, const fs::path& file, int index, int nq,
                           std::optional<uint64_t>* checksum) {
  const Site site{file, SceneGroupPath(index), false};
  const std::string name = site.path.substr(site.path.rfind('/') + 1);
  if (!Exists(scenes, name.c_str())) site.Fail("missing group");
  Handle group = site.Own(H5Gopen2(scenes, name.c_str(), H5P_DEFAULT), H5Gclose, "cannot open group");
  const hid_t g = group.get();
  if (!HasAttribute(g, "complete")) site.Fail("incomplete scene (no 'complete' attribute)");

  SceneRecord record;
  record.scene_seed = ReadScalarAttribute<uint64_t>(g, site, "scene_seed", H5T_NATIVE_UINT64);
  record.env = ReadScalarAttribute<int32_t>(g, site, "env", H5T_NATIVE_INT32);
  const std::string task = ReadStringAttribute(g, site, "task");
  if (task != ToString(Task::Grasp) && task != ToString(Task::Place))
    site.At("@task").Fail("task '" + Excerpt(task) + "': expected grasp or place");
  record.task = ParseTask(task);
  *checksum = std::nullopt;
  if (HasAttribute(g, "checksum"))
    *checksum = ReadScalarAttribute<uint64_t>(g, site, "checksum", H5T_NATIVE_UINT64);
  ReadClouds(g, site, &record);
  record.cuboids = ReadCuboids(g, site);
  record.samples = ReadSamples(g, site, static_cast<hsize_t>(nq));

  std::string why;
  if (!IsValidRecord(record, nq, index, &why)) site.FileFail(why);
  return record;
}

}  // namespace

// ---- writer -----------------------------------------------------------------------------------------

struct DatasetWriter::Impl {
  DatasetHeader header;
  fs::path path;
  Handle file;    // the .partial
  Handle scenes;  // its /scenes group
  std::set<int> complete;
  int dropped = 0;

  Site Root() const { return Site{fs::path(path.string() + ".partial"), "/", true}; }
  void CheckOpen() const {
    if (file.get() < 0) Root().FileFail("the writer is finished");
  }

  void Write(int index, const SceneRecord& record, const TestWrite& how) {
    const Site root = Root();
    CheckOpen();
    if (index < 0) root.FileFail("scene index " + std::to_string(index) + " is negative");
    const Site site{root.file, SceneGroupPath(index), true};
    if (complete.count(index)) site.Fail("scene already written");
    std::string why;
    if (how.validate && !IsValidRecord(record, header.nq, index, &why)) root.FileFail("cannot write " + why);
    const std::string name = site.path.substr(site.path.rfind('/') + 1);
    // A group without "complete" (left by a crash or the test hook) is replaced.
    if (Exists(scenes.get(), name.c_str()))
      site.Check(H5Ldelete(scenes.get(), name.c_str(), H5P_DEFAULT), "cannot delete the incomplete group");
    {
      Handle group = site.Own(H5Gcreate2(scenes.get(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                              H5Gclose, "cannot create group");
      const hid_t g = group.get();
      WriteScalarAttribute<uint64_t>(g, site, "scene_seed", H5T_NATIVE_UINT64, H5T_STD_U64LE,
                                     record.scene_seed);
      WriteScalarAttribute<int32_t>(g, site, "env", H5T_NATIVE_INT32, H5T_STD_I32LE, record.env);
      WriteStringAttribute(g, site, "task", ToString(record.task));
      WriteScalarAttribute<uint64_t>(g, site, "checksum", H5T_NATIVE_UINT64, H5T_STD_U64LE,
                                     SceneChecksum(header, index, record));
      WritePoints(g, site, "target_points", record.target_points);
      WritePoints(g, site, "obstacle_points", record.obstacle_points);
      WriteCuboids(g, site, record.cuboids);
      const bool take_nq = !how.validate && !record.samples.empty();
      WriteSamples(g, site, record.samples, take_nq ? record.samples[0].q.size() : header.nq);
      // Everything above is flushed before "complete" exists on disk; then "complete" is flushed.
      site.Check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "cannot flush");
      if (how.mark_complete)
        WriteScalarAttribute<int8_t>(g, site, "complete", H5T_NATIVE_INT8, H5T_STD_I8LE, 1);
    }
    site.Check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "cannot flush");
    if (how.mark_complete) complete.insert(index);
  }

  // Resume: a complete scene must read back to the content its checksum was computed from.
  void Verify(int index) const {
    const Site site{Root().file, SceneGroupPath(index), false};
    const std::string scene = "scene " + std::to_string(index) + ": ";
    std::optional<uint64_t> checksum;
    SceneRecord record;
    try {
      record = ReadSceneGroup(scenes.get(), site.file, index, header.nq, &checksum);
    } catch (const InputError& e) {
      throw InputError(std::string(e.what()) + " (cannot resume: delete it to start over)");
    }
    if (!checksum) site.FileFail(scene + "no checksum to verify it against: delete it to start over");
    if (*checksum != SceneChecksum(header, index, record))
      site.FileFail(scene +
                    "content does not match its checksum (corrupted .partial): delete it to start over");
  }

  // Resume: read and compare the header, index the complete scenes, delete the incomplete ones.
  void Resume() {
    const Site root{Root().file, "/", false};
    const DatasetHeader existing = ReadHeader(file.get(), root);
    const std::string field = HeaderDifference(existing, header);
    if (!field.empty())
      root.At("@" + field)
          .Fail("cannot resume: " + field + " differs from this run's (delete the file to start over)");
    const Site scenes_site = root.At("scenes");
    if (!Exists(file.get(), "scenes")) scenes_site.Fail("missing group");
    scenes = scenes_site.Own(H5Gopen2(file.get(), "scenes", H5P_DEFAULT), H5Gclose, "cannot open group");
    for (const std::string& name : LinkNames(scenes.get(), scenes_site)) {
      const int index = ParseIndexName(name);
      if (index < 0 || SceneGroupPath(index) != scenes_site.At(name).path)
        scenes_site.At(name).Fail("not a scene group name (expected " + SceneGroupPath(std::max(index, 0)) +
                                  ")");
      bool done = false;
      {
        Handle group = scenes_site.At(name).Own(H5Gopen2(scenes.get(), name.c_str(), H5P_DEFAULT), H5Gclose,
                                                "cannot open group");
        done = HasAttribute(group.get(), "complete");
      }
      if (done) {
        Verify(index);
        complete.insert(index);
      } else {
        Site{root.file, scenes_site.At(name).path, true}.Check(
            H5Ldelete(scenes.get(), name.c_str(), H5P_DEFAULT), "cannot delete the incomplete group");
        ++dropped;
      }
    }
    if (dropped > 0) Root().Check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "cannot flush");
  }
};

DatasetWriter::DatasetWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DatasetWriter::DatasetWriter(DatasetWriter&&) noexcept = default;
DatasetWriter& DatasetWriter::operator=(DatasetWriter&& other) noexcept {
  Hdf5Lock lock;
  impl_ = std::move(other.impl_);
  return *this;
}
DatasetWriter::~DatasetWriter() {
  Hdf5Lock lock;
  impl_.reset();
}

DatasetWriter DatasetWriter::Create(const fs::path& path, const DatasetHeader& header) {
  Hdf5Lock lock;
  auto impl = std::make_unique<Impl>();
  impl->header = header;
  impl->path = path;
  const Site root = impl->Root();
  std::string why;
  if (!header.IsValid(&why)) root.FileFail("invalid header: " + why);
  Handle fapl = FileAccess(root);
  impl->file = root.Own(H5Fcreate(root.file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose,
                        "cannot create file");
  WriteHeader(impl->file.get(), root, header);
  impl->scenes =
      root.At("scenes").Own(H5Gcreate2(impl->file.get(), "scenes", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                            H5Gclose, "cannot create group");
  root.Check(H5Fflush(impl->file.get(), H5F_SCOPE_GLOBAL), "cannot flush");
  return DatasetWriter(std::move(impl));
}

DatasetWriter DatasetWriter::Open(const fs::path& path, const DatasetHeader& header) {
  Hdf5Lock lock;
  const fs::path partial(path.string() + ".partial");
  std::error_code ec;
  if (!fs::exists(partial, ec)) {
    if (fs::exists(path, ec))
      throw InputError(path.string() + ": already finished (read it, or delete it to collect again)");
    return Create(path, header);
  }
  auto impl = std::make_unique<Impl>();
  impl->header = header;
  impl->path = path;
  std::string why;
  if (!header.IsValid(&why)) impl->Root().FileFail("invalid header: " + why);
  try {
    impl->file = OpenFile(Site{partial, "/", false}, H5F_ACC_RDWR);
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) + " (cannot resume: delete it to start over)");
  }
  impl->Resume();
  return DatasetWriter(std::move(impl));
}

const DatasetHeader& DatasetWriter::header() const {
  return impl_->header;
}
const fs::path& DatasetWriter::path() const {
  return impl_->path;
}
fs::path DatasetWriter::partial_path() const {
  return impl_->Root().file;
}
int DatasetWriter::NumDropped() const {
  return impl_->dropped;
}

bool DatasetWriter::HasScene(int index) const {
  Hdf5Lock lock;
  return impl_->complete.count(index) > 0;
}

std::vector<int> DatasetWriter::CompleteScenes() const {
  Hdf5Lock lock;
  return {impl_->complete.begin(), impl_->complete.end()};
}

void DatasetWriter::WriteScene(int index, const SceneRecord& record) {
  Hdf5Lock lock;
  impl_->Write(index, record, TestWrite{});
}

void DatasetWriter::WriteSceneForTesting(int index, const SceneRecord& record, const TestWrite& how) {
  Hdf5Lock lock;
  impl_->Write(index, record, how);
}

void DatasetWriter::Finish() {
  Hdf5Lock lock;
  Impl& w = *impl_;
  const Site root = w.Root();
  w.CheckOpen();
  int k = 0;
  for (int index : w.complete) {
    if (index != k) Site{root.file, SceneGroupPath(k), false}.Fail("missing: cannot finish");
    ++k;
  }
  WriteScalarAttribute<int32_t>(w.file.get(), root, "num_scenes", H5T_NATIVE_INT32, H5T_STD_I32LE, k);
  w.scenes.Reset();
  root.Check(H5Fflush(w.file.get(), H5F_SCOPE_GLOBAL), "cannot flush");
  root.Check(H5Fclose(w.file.Release()), "cannot close");
  SyncFile(root.file);
  RenameNoReplace(root.file, w.path);  // a finished dataset is never replaced (InputError if one appeared)
}

// ---- reader -----------------------------------------------------------------------------------------

struct DatasetReader::Impl {
  DatasetHeader header;
  fs::path path;
  Handle file;
  Handle scenes;
  int num_scenes = 0;
};

DatasetReader::DatasetReader(const fs::path& file) {
  Hdf5Lock lock;
  auto impl = std::make_unique<Impl>();  // destroyed (closing its handles) before the lock is released
  Impl& r = *impl;
  r.path = file;
  const Site root{file, "/", false};
  r.file = OpenFile(root, H5F_ACC_RDONLY);
  r.header = ReadHeader(r.file.get(), root);
  if (!HasAttribute(r.file.get(), "num_scenes")) root.Fail("no num_scenes: an unfinished dataset");
  r.num_scenes = ReadScalarAttribute<int32_t>(r.file.get(), root, "num_scenes", H5T_NATIVE_INT32);
  const Site scenes_site = root.At("scenes");
  if (!Exists(r.file.get(), "scenes")) scenes_site.Fail("missing group");
  r.scenes = scenes_site.Own(H5Gopen2(r.file.get(), "scenes", H5P_DEFAULT), H5Gclose, "cannot open group");
  const size_t links = LinkNames(r.scenes.get(), scenes_site).size();
  if (r.num_scenes < 0 || links != static_cast<size_t>(r.num_scenes))
    scenes_site.Fail(std::to_string(links) +
                     " groups, expected num_scenes = " + std::to_string(r.num_scenes));
  impl_ = std::move(impl);
}

DatasetReader::DatasetReader(DatasetReader&&) noexcept = default;
DatasetReader& DatasetReader::operator=(DatasetReader&& other) noexcept {
  Hdf5Lock lock;
  impl_ = std::move(other.impl_);
  return *this;
}
DatasetReader::~DatasetReader() {
  Hdf5Lock lock;
  impl_.reset();
}

const DatasetHeader& DatasetReader::header() const {
  return impl_->header;
}
const fs::path& DatasetReader::path() const {
  return impl_->path;
}
int DatasetReader::NumScenes() const {
  return impl_->num_scenes;
}

SceneRecord DatasetReader::ReadScene(int index) const {
  Hdf5Lock lock;
  const Impl& r = *impl_;
  const Site site{r.path, SceneGroupPath(index), false};
  if (index < 0 || index >= r.num_scenes)
    site.Fail("scene index out of range (" + std::to_string(r.num_scenes) + " scenes)");
  std::optional<uint64_t> checksum;
  SceneRecord record = ReadSceneGroup(r.scenes.get(), r.path, index, r.header.nq, &checksum);
  // A scene without a checksum (from a writer that stored none) is read unverified.
  if (checksum && *checksum != SceneChecksum(r.header, index, record))
    site.FileFail("scene " + std::to_string(index) +
                  ": content does not match its checksum (corrupted file)");
  return record;
}

}  // namespace wts
