#pragma once
// Rollout datasets: the labelled start configurations that train the affordance model. One HDF5 file per
// collection run, written by `wts collect` and read by `wts train`.
//
// Layout (inspect with `h5dump -A file.h5` for the header, `h5dump file.h5` for everything):
//   /                      attributes: format ("wts-rollouts-1"), skill, robot, nq (int32),
//                          joint_names (nq strings), settings_json, num_scenes (int32, written by Finish);
//                          every string attribute is fixed-length, NUL-padded UTF-8 (libhdf5 reads a
//                          variable-length one from a heap whose bytes it trusts; such files are refused)
//   /scenes/<000042>       one group per scene, named by its zero-padded index (6 digits, wider past 999999);
//                          attributes: scene_seed (uint64), env (int32, 1..6), task ("grasp" | "place"),
//                          checksum (uint64: the header, the index and the content, hashed as the
//                          Fingerprint is), complete (int8 = 1, written last)
//     target_points        (N, 3) float32, world frame, m
//     obstacle_points      (M, 3) float32, world frame, m (M = 0 for env 1: zero-sized datasets are fine)
//     cuboid_centre        (C, 3) float64, X_WB translation, m
//     cuboid_rotation      (C, 3, 3) float64, R_WB row-major (yaw-only when estimated, stored in full)
//     cuboid_half_extents  (C, 3) float64, in B, m
//     cuboid_label         (C) uint8, Role (0 table, 1 target, 2 obstacle, 3 structure)
//     cuboid_segment       (C) int32
//     q                    (S, nq) float64, start configurations, rad
//     label                (S) int8, 1 = the skill succeeded from q, 0 = it failed
//     reason               (S) variable-length UTF-8 strings, why q failed ("" when label is 1 or unknown),
//                          stored contiguously; their heap references are checked in the file before reading
//
// Crash safety and resume. A run writes "<path>.partial"; each scene group is written, its "complete"
// attribute is written last, and the file is flushed (H5Fflush) before WriteScene returns, so after a crash
// every scene that WriteScene returned from is on disk and counted complete. DatasetWriter::Open on an
// existing .partial checks that its header equals the new run's (InputError otherwise: resuming with other
// settings would mix two datasets), reads back every complete scene and refuses one whose content does not
// give its checksum (a corrupted .partial would otherwise resume into another dataset), deletes every scene
// group without "complete" (H5Ldelete), and lets the caller skip the scenes HasScene reports. Finish() checks
// the complete scenes are exactly 0..K-1, writes num_scenes, closes, fsyncs and renames the .partial over
// `path`: the final name only ever holds a finished dataset. Scenes may be written in any order (parallel
// collection); the file content a reader sees, and the Fingerprint, depend only on the records and their
// indices, not on the order or the thread count. Limits: HDF5 1.10 has no journal. A process killed in the
// middle of a scene normally leaves the last flush plus an incomplete group (dropped on resume), but a kill
// or power loss during a flush or a metadata cache eviction can, rarely, leave a .partial HDF5 cannot open:
// Open then throws InputError naming it and saying "delete it to start over". Deleted groups leave unused
// space in the .partial (HDF5 does not reclaim it; h5repack does).
//
// Threads: the serial HDF5 library is not thread-safe; every public function here takes one process-wide
// lock, so workers may call WriteScene concurrently (the writes serialise; compute outside them).
// Errors: one line naming the file and the HDF5 path, e.g.
//   "a.h5: /scenes/000002/q: expected shape (S, 7), got (4, 6)". Every dataset and attribute is checked
//   (datatype class, variable-length strings, shape, declared size against the file's size and a 2 GiB
//   per-read budget) before anything is allocated or read. Bad or foreign files -> InputError,
//   failures to create, write or rename -> IoError, misuse (duplicate scene, header mismatch) -> InputError.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/scene.h"
#include "perception/cuboid.h"

namespace wts {

inline constexpr const char* kDatasetFormat = "wts-rollouts-1";

// One labelled start configuration.
struct Sample {
  Eigen::VectorXd q;   // (nq) rad
  int label = 0;       // 0 or 1
  std::string reason;  // why the skill failed from q ("" for a success)
};

// One generated scene: the observation the model sees and its labelled samples.
struct SceneRecord {
  uint64_t scene_seed = 0;
  int env = 1;  // environment type 1..6
  Task task = Task::Grasp;
  std::vector<Eigen::Vector3f> target_points;    // (N) world frame, m
  std::vector<Eigen::Vector3f> obstacle_points;  // (M) world frame, m
  std::vector<Cuboid> cuboids;                   // (C) the known obstacles
  std::vector<Sample> samples;                   // (S)
};

struct DatasetHeader {
  std::string format = kDatasetFormat;
  std::string skill;                     // "grasp" | "place"
  std::string robot;                     // robot model name, e.g. "sawyer"
  int nq = 0;                            // joints per configuration
  std::vector<std::string> joint_names;  // (nq)
  // The collection settings (seed, env, scenes, configs per scene, extra-negative fraction, noise, ...) as a
  // JSON text. Compared byte for byte on resume: the caller must produce it deterministically.
  std::string settings_json = "{}";

  // format == kDatasetFormat, skill "grasp" or "place", robot non-empty, nq > 0, nq joint names,
  // settings_json a JSON object.
  bool IsValid(std::string* why) const;
  bool operator==(const DatasetHeader&) const = default;
};

// Checks a record against nq: every q has nq finite values, labels in {0, 1}, finite points and cuboids,
// env in 1..6. Returns false with *why = "<hdf5 path of the offending dataset>: <what>".
bool IsValidRecord(const SceneRecord& record, int nq, int index, std::string* why);

// HDF5 group path of scene `index`: "/scenes/000042".
std::string SceneGroupPath(int index);

class DatasetWriter {
 public:
  // Starts a new run: creates "<path>.partial" (replacing any old one). Throws InputError for an invalid
  // header, IoError if the file cannot be created.
  static DatasetWriter Create(const std::filesystem::path& path, const DatasetHeader& header);
  // Resumes the run in "<path>.partial" if it exists (header must equal `header`, else InputError naming the
  // file and the field; incomplete scene groups are deleted), else Create. Throws InputError if `path`
  // itself exists and no .partial does (the run is finished: read it with DatasetReader instead).
  static DatasetWriter Open(const std::filesystem::path& path, const DatasetHeader& header);

  DatasetWriter(DatasetWriter&&) noexcept;
  DatasetWriter& operator=(DatasetWriter&&) noexcept;
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;
  // Closes the .partial without renaming it (no Finish): the run stays resumable with Open.
  ~DatasetWriter();

  const DatasetHeader& header() const;
  const std::filesystem::path& path() const;   // the final name
  std::filesystem::path partial_path() const;  // "<path>.partial"
  int NumDropped() const;                      // incomplete groups deleted when resuming

  bool HasScene(int index) const;           // complete in the .partial
  std::vector<int> CompleteScenes() const;  // ascending
  // Writes and flushes scene `index` (>= 0). Throws InputError if it is already complete (a scene is never
  // written twice) or the record is invalid (IsValidRecord), IoError if HDF5 cannot write.
  void WriteScene(int index, const SceneRecord& record);
  // Checks the complete scenes are 0..K-1 (InputError naming the first missing one otherwise), writes
  // num_scenes = K, closes and atomically renames the .partial to path(). The writer is then closed: any
  // further call throws InputError.
  void Finish();

  // Test hook. mark_complete = false leaves the group as a crash in the middle of WriteScene would (no
  // "complete" attribute); validate = false writes a corrupt scene for the reader's checks (q columns from
  // the samples, which must all have the same size).
  struct TestWrite {
    bool mark_complete = true;
    bool validate = true;
  };
  void WriteSceneForTesting(int index, const SceneRecord& record, const TestWrite& how);

 private:
  struct Impl;
  explicit DatasetWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

class DatasetReader {
 public:
  // Opens a finished dataset and reads its header. Throws InputError naming the file (missing, not HDF5,
  // wrong format, invalid header, unfinished).
  explicit DatasetReader(const std::filesystem::path& file);
  DatasetReader(DatasetReader&&) noexcept;
  DatasetReader& operator=(DatasetReader&&) noexcept;
  DatasetReader(const DatasetReader&) = delete;
  DatasetReader& operator=(const DatasetReader&) = delete;
  ~DatasetReader();

  const DatasetHeader& header() const;
  const std::filesystem::path& path() const;
  int NumScenes() const;
  // Reads and validates scene `index` in [0, NumScenes()): shapes (points (N, 3), q (S, nq), one label and
  // reason per q, consistent cuboid datasets), values (IsValidRecord) and the checksum when the scene has
  // one. Throws InputError naming the file and the dataset path.
  SceneRecord ReadScene(int index) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Canonical 64-bit fingerprints of the content (Mix64 over the values' bit patterns, sizes included, scenes
// in index order): equal content <=> equal fingerprint (up to hash collisions), whatever HDF5's byte layout,
// write order or thread count.
uint64_t Fingerprint(const DatasetHeader& header);
uint64_t Fingerprint(const SceneRecord& record);
uint64_t Fingerprint(const DatasetHeader& header, const std::vector<SceneRecord>& scenes);
// Reads a finished dataset file and fingerprints it (same value as the overload above on its content).
uint64_t DatasetFingerprint(const std::filesystem::path& file);

}  // namespace wts
