#include "sim/dataset.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
// The HDF5 C API, to corrupt files the way a foreign writer or a damaged disk would (libhdf5 is linked in
// through wts_sim; Debian installs the serial headers under hdf5/serial).
#if __has_include(<hdf5/serial/hdf5.h>)
#include <hdf5/serial/hdf5.h>
#else
#include <hdf5.h>
#endif

#include "core/error.h"
#include "core/rng.h"

namespace wts {
namespace {
namespace fs = std::filesystem;

constexpr int kNq = 7;

DatasetHeader MakeHeader(const std::string& settings = R"({"seed":3,"env":2,"scenes":4})") {
  DatasetHeader h;
  h.skill = "grasp";
  h.robot = "sawyer";
  h.nq = kNq;
  for (int i = 0; i < kNq; ++i) h.joint_names.push_back("right_j" + std::to_string(i));
  h.settings_json = settings;
  return h;
}

std::vector<Eigen::Vector3f> RandomPoints(Rng& rng, int n) {
  std::vector<Eigen::Vector3f> points(n);
  for (auto& p : points)
    p = Eigen::Vector3f(float(rng.Uniform(-1, 1)), float(rng.Uniform(-1, 1)), float(rng.Uniform(0, 1)));
  return points;
}

// Random content; sizes chosen by the caller so that empty arrays are exercised.
SceneRecord RandomRecord(uint64_t seed, int env, int targets, int obstacles, int cuboids, int samples) {
  Rng rng(seed);
  SceneRecord r;
  r.scene_seed = rng.Next();
  r.env = env;
  r.task = (seed % 2) ? Task::Place : Task::Grasp;
  r.target_points = RandomPoints(rng, targets);
  r.obstacle_points = RandomPoints(rng, obstacles);
  for (int i = 0; i < cuboids; ++i) {
    Cuboid b;
    b.X_WB = YawPose(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(0, 1), rng.Uniform(-3, 3));
    b.half_extents = Vec3(rng.Uniform(0.01, 0.2), rng.Uniform(0.01, 0.2), rng.Uniform(0.01, 0.2));
    b.label = static_cast<Role>(rng.UniformInt(0, 3));
    b.segment = rng.UniformInt(0, 40);
    r.cuboids.push_back(b);
  }
  const char* reasons[] = {"", "collision with obstacle_3", "ik failed", "grasp slipped \xc2\xb7 unicode"};
  for (int i = 0; i < samples; ++i) {
    Sample s;
    s.q = Eigen::VectorXd(kNq);
    for (int j = 0; j < kNq; ++j) s.q[j] = rng.Uniform(-3, 3);
    s.label = rng.UniformInt(0, 1);
    s.reason = s.label ? "" : reasons[rng.UniformInt(1, 3)];
    r.samples.push_back(s);
  }
  return r;
}

// Four scenes: full, env 1 without obstacle points, zero samples, nothing but targets.
std::vector<SceneRecord> FourScenes() {
  return {RandomRecord(11, 2, 50, 80, 5, 9), RandomRecord(12, 1, 40, 0, 1, 6),
          RandomRecord(13, 4, 30, 20, 3, 0), RandomRecord(14, 1, 1, 0, 0, 1)};
}

void ExpectSameRecord(const SceneRecord& a, const SceneRecord& b) {
  EXPECT_EQ(a.scene_seed, b.scene_seed);
  EXPECT_EQ(a.env, b.env);
  EXPECT_EQ(a.task, b.task);
  EXPECT_EQ(a.target_points, b.target_points);
  EXPECT_EQ(a.obstacle_points, b.obstacle_points);
  ASSERT_EQ(a.cuboids.size(), b.cuboids.size());
  for (size_t i = 0; i < a.cuboids.size(); ++i) {
    EXPECT_EQ(a.cuboids[i].X_WB.matrix(), b.cuboids[i].X_WB.matrix()) << "cuboid " << i;
    EXPECT_EQ(a.cuboids[i].half_extents, b.cuboids[i].half_extents) << "cuboid " << i;
    EXPECT_EQ(a.cuboids[i].label, b.cuboids[i].label) << "cuboid " << i;
    EXPECT_EQ(a.cuboids[i].segment, b.cuboids[i].segment) << "cuboid " << i;
  }
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (size_t i = 0; i < a.samples.size(); ++i) {
    EXPECT_EQ(a.samples[i].q, b.samples[i].q) << "sample " << i;
    EXPECT_EQ(a.samples[i].label, b.samples[i].label) << "sample " << i;
    EXPECT_EQ(a.samples[i].reason, b.samples[i].reason) << "sample " << i;
  }
}

// Runs `f`, expecting an E whose message is one line containing every string of `parts`.
template <typename E, typename F>
void ExpectError(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const E& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    for (const auto& part : parts)
      EXPECT_NE(m.find(part), std::string::npos) << "'" << part << "' not in: " << m;
  }
}

class DatasetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ =
        fs::temp_directory_path() / ("wts_dataset_test_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path File(const std::string& name) const { return dir_ / name; }

  // Writes `records` in the given order of indices and finishes.
  fs::path WriteAll(const std::string& name, const std::vector<SceneRecord>& records,
                    const std::vector<int>& order, const DatasetHeader& header = MakeHeader()) {
    DatasetWriter w = DatasetWriter::Create(File(name), header);
    for (int i : order) w.WriteScene(i, records[i]);
    w.Finish();
    return File(name);
  }

  fs::path dir_;
};

TEST_F(DatasetTest, RoundTripKeepsEveryField) {
  const auto records = FourScenes();
  const fs::path file = WriteAll("a.h5", records, {0, 1, 2, 3});
  EXPECT_TRUE(fs::exists(file));
  EXPECT_FALSE(fs::exists(File("a.h5.partial")));

  const DatasetReader reader(file);
  EXPECT_EQ(reader.header(), MakeHeader());
  ASSERT_EQ(reader.NumScenes(), 4);
  for (int i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    ExpectSameRecord(reader.ReadScene(i), records[i]);
  }
  EXPECT_EQ(DatasetFingerprint(file), Fingerprint(MakeHeader(), records));
}

TEST_F(DatasetTest, EmptyDatasetRoundTrips) {
  const fs::path file = WriteAll("empty.h5", {}, {});
  EXPECT_EQ(DatasetReader(file).NumScenes(), 0);
}

TEST_F(DatasetTest, FingerprintSeesEveryChange) {
  const auto records = FourScenes();
  const uint64_t base = Fingerprint(MakeHeader(), records);
  auto changed = records;
  changed[1].samples[2].q[3] = std::nextafter(changed[1].samples[2].q[3], 10.0);
  EXPECT_NE(Fingerprint(MakeHeader(), changed), base);
  changed = records;
  changed[0].samples[0].reason += "x";
  EXPECT_NE(Fingerprint(MakeHeader(), changed), base);
  changed = records;
  std::swap(changed[0], changed[1]);  // order matters: scenes are identified by index
  EXPECT_NE(Fingerprint(MakeHeader(), changed), base);
  changed = records;
  changed[2].cuboids[0].segment += 1;
  EXPECT_NE(Fingerprint(MakeHeader(), changed), base);
  // A point moved from the target cloud to the obstacle cloud is a different record.
  changed = records;
  changed[0].obstacle_points.push_back(changed[0].target_points.back());
  changed[0].target_points.pop_back();
  EXPECT_NE(Fingerprint(MakeHeader(), changed), base);
  EXPECT_NE(Fingerprint(MakeHeader("{}"), records), base);
}

TEST_F(DatasetTest, SceneOrderDoesNotMatter) {
  const auto records = FourScenes();
  const fs::path in_order = WriteAll("in_order.h5", records, {0, 1, 2, 3});
  const fs::path shuffled = WriteAll("shuffled.h5", records, {3, 1, 0, 2});
  EXPECT_EQ(DatasetFingerprint(shuffled), DatasetFingerprint(in_order));
  const DatasetReader a(in_order), b(shuffled);
  ASSERT_EQ(b.NumScenes(), 4);
  for (int i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    ExpectSameRecord(b.ReadScene(i), a.ReadScene(i));
  }
}

TEST_F(DatasetTest, ConcurrentWritersGiveTheSameDataset) {
  const auto records = FourScenes();
  const fs::path serial = WriteAll("serial.h5", records, {0, 1, 2, 3});
  DatasetWriter w = DatasetWriter::Create(File("threads.h5"), MakeHeader());
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t)
    threads.emplace_back([&, t] {
      for (int i = t; i < 4; i += 2) w.WriteScene(i, records[i]);
    });
  for (auto& thread : threads) thread.join();
  w.Finish();
  EXPECT_EQ(DatasetFingerprint(File("threads.h5")), DatasetFingerprint(serial));
}

// After a crash: scenes 0 and 1 complete, scene 2 half written. Resume, finish, compare with one clean run.
void ExpectResumeCompletes(const fs::path& file, const std::vector<SceneRecord>& records,
                           const fs::path& clean) {
  ASSERT_FALSE(fs::exists(file));
  ASSERT_TRUE(fs::exists(fs::path(file.string() + ".partial")));
  DatasetWriter w = DatasetWriter::Open(file, MakeHeader());
  EXPECT_EQ(w.CompleteScenes(), (std::vector<int>{0, 1}));
  EXPECT_TRUE(w.HasScene(0));
  EXPECT_TRUE(w.HasScene(1));
  EXPECT_FALSE(w.HasScene(2));
  EXPECT_FALSE(w.HasScene(3));
  EXPECT_EQ(w.NumDropped(), 1);
  ExpectError<InputError>([&] { w.WriteScene(1, records[1]); },
                          {".partial", "/scenes/000001", "already written"});
  for (int i = 0; i < 4; ++i)
    if (!w.HasScene(i)) w.WriteScene(i, records[i]);
  w.Finish();

  const DatasetReader reader(file);  // checks /scenes holds exactly num_scenes groups
  EXPECT_EQ(reader.NumScenes(), 4);
  EXPECT_EQ(DatasetFingerprint(file), DatasetFingerprint(clean));
  EXPECT_FALSE(fs::exists(fs::path(file.string() + ".partial")));
}

// Writes scenes 0 and 1 and half of scene 2 (with other content than the final one: it must be dropped), then
// calls crash() while the writer is still open.
void WriteUntilCrash(const fs::path& file, const std::vector<SceneRecord>& records,
                     const std::function<void()>& crash) {
  DatasetWriter w = DatasetWriter::Create(file, MakeHeader());
  w.WriteScene(0, records[0]);
  w.WriteScene(1, records[1]);
  w.WriteSceneForTesting(2, records[3], {.mark_complete = false});
  crash();
}

TEST_F(DatasetTest, ResumeAfterWriterDestroyedWithoutFinish) {
  const auto records = FourScenes();
  const fs::path clean = WriteAll("clean.h5", records, {0, 1, 2, 3});
  WriteUntilCrash(File("run.h5"), records, [] {});  // the writer is destroyed without Finish
  ExpectResumeCompletes(File("run.h5"), records, clean);
}

TEST_F(DatasetTest, ResumeAfterProcessKilledMidRun) {
  const auto records = FourScenes();
  const fs::path clean = WriteAll("clean.h5", records, {0, 1, 2, 3});
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::alarm(30);  // never hang the suite
    // _exit: no destructor runs, the file is never closed, as when the process is killed.
    WriteUntilCrash(File("run.h5"), records, [] { ::_exit(0); });
    ::_exit(1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child status " << status;
  ExpectResumeCompletes(File("run.h5"), records, clean);
}

TEST_F(DatasetTest, ResumeWithOtherSettingsIsRefused) {
  const auto records = FourScenes();
  {
    DatasetWriter w = DatasetWriter::Create(File("run.h5"), MakeHeader());
    w.WriteScene(0, records[0]);
  }
  ExpectError<InputError>([&] { DatasetWriter::Open(File("run.h5"), MakeHeader(R"({"seed":4})")); },
                          {"run.h5.partial", "settings_json", "cannot resume"});
  DatasetHeader other_nq = MakeHeader();
  other_nq.nq = 6;
  other_nq.joint_names.pop_back();
  ExpectError<InputError>([&] { DatasetWriter::Open(File("run.h5"), other_nq); }, {"run.h5.partial", "nq"});
  DatasetHeader other_skill = MakeHeader();
  other_skill.skill = "place";
  ExpectError<InputError>([&] { DatasetWriter::Open(File("run.h5"), other_skill); },
                          {"run.h5.partial", "skill"});
  // The refused attempts left the partial run intact.
  EXPECT_EQ(DatasetWriter::Open(File("run.h5"), MakeHeader()).CompleteScenes(), std::vector<int>{0});
}

TEST_F(DatasetTest, OpenOnAFinishedRunIsRefused) {
  const fs::path file = WriteAll("done.h5", FourScenes(), {0, 1, 2, 3});
  ExpectError<InputError>([&] { DatasetWriter::Open(file, MakeHeader()); }, {"done.h5", "already finished"});
}

TEST_F(DatasetTest, FinishWithAGapIsRefused) {
  const auto records = FourScenes();
  DatasetWriter w = DatasetWriter::Create(File("gap.h5"), MakeHeader());
  w.WriteScene(0, records[0]);
  w.WriteScene(2, records[2]);
  ExpectError<InputError>([&] { w.Finish(); }, {"gap.h5.partial", "/scenes/000001", "missing"});
  EXPECT_FALSE(fs::exists(File("gap.h5")));
}

TEST_F(DatasetTest, InvalidRecordsAreRefusedOnWrite) {
  DatasetWriter w = DatasetWriter::Create(File("bad.h5"), MakeHeader());
  SceneRecord r = RandomRecord(5, 2, 10, 10, 1, 3);
  r.samples[1].q = Eigen::VectorXd::Zero(kNq - 1);
  ExpectError<InputError>([&] { w.WriteScene(4, r); },
                          {"bad.h5.partial", "/scenes/000004/q", "row 1", "nq = 7"});
  r = RandomRecord(5, 2, 10, 10, 1, 3);
  r.samples[2].label = 2;
  ExpectError<InputError>([&] { w.WriteScene(4, r); }, {"/scenes/000004/label", "row 2"});
  r = RandomRecord(5, 2, 10, 10, 1, 3);
  r.obstacle_points[3].x() = std::numeric_limits<float>::quiet_NaN();
  ExpectError<InputError>([&] { w.WriteScene(4, r); }, {"/scenes/000004/obstacle_points", "row 3"});
  r = RandomRecord(5, 7, 10, 10, 1, 3);
  ExpectError<InputError>([&] { w.WriteScene(4, r); }, {"/scenes/000004/@env"});
  EXPECT_FALSE(w.HasScene(4));
}

TEST_F(DatasetTest, MissingAndForeignFilesAreInputErrors) {
  ExpectError<InputError>([&] { DatasetReader reader(File("missing.h5")); }, {"missing.h5", "no such file"});
  {
    std::ofstream out(File("noise.h5"), std::ios::binary);
    Rng rng(99);
    for (int i = 0; i < 4096; ++i) out.put(static_cast<char>(rng.Next() & 0xff));
  }
  ExpectError<InputError>([&] { DatasetReader reader(File("noise.h5")); }, {"noise.h5", "not an HDF5 file"});
  // A .partial of random bytes cannot be resumed either.
  fs::copy_file(File("noise.h5"), File("noise2.h5.partial"));
  ExpectError<InputError>([&] { DatasetWriter::Open(File("noise2.h5"), MakeHeader()); },
                          {"noise2.h5.partial", "not an HDF5 file", "delete it"});
  // An unfinished run is not a dataset.
  { DatasetWriter w = DatasetWriter::Create(File("unfinished.h5"), MakeHeader()); }
  ExpectError<InputError>([&] { DatasetReader reader(File("unfinished.h5.partial")); },
                          {"unfinished.h5.partial", "unfinished"});
}

// A scene written without validation (as a foreign or corrupted file would hold it).
fs::path WriteCorruptScene(const fs::path& file, const SceneRecord& bad) {
  DatasetWriter w = DatasetWriter::Create(file, MakeHeader());
  w.WriteScene(0, RandomRecord(21, 2, 5, 5, 1, 2));
  w.WriteSceneForTesting(1, bad, {.validate = false});
  w.Finish();
  return file;
}

TEST_F(DatasetTest, CorruptScenesNameFileAndDataset) {
  SceneRecord wrong_nq = RandomRecord(22, 2, 5, 5, 1, 3);
  for (auto& s : wrong_nq.samples) s.q = Eigen::VectorXd::Ones(kNq - 1);
  const fs::path a = WriteCorruptScene(File("wrong_nq.h5"), wrong_nq);
  const DatasetReader reader(a);
  EXPECT_NO_THROW(reader.ReadScene(0));
  ExpectError<InputError>([&] { reader.ReadScene(1); },
                          {"wrong_nq.h5", "/scenes/000001/q", "expected shape (S, 7), got (3, 6)"});
  ExpectError<InputError>([&] { DatasetFingerprint(a); }, {"wrong_nq.h5", "/scenes/000001/q"});
  ExpectError<InputError>([&] { reader.ReadScene(2); }, {"wrong_nq.h5", "/scenes/000002", "out of range"});

  SceneRecord bad_label = RandomRecord(23, 2, 5, 5, 1, 3);
  bad_label.samples[1].label = 5;
  const DatasetReader b(WriteCorruptScene(File("bad_label.h5"), bad_label));
  ExpectError<InputError>([&] { b.ReadScene(1); }, {"bad_label.h5", "/scenes/000001/label", "row 1"});

  SceneRecord nan_q = RandomRecord(24, 2, 5, 5, 1, 3);
  nan_q.samples[2].q[0] = std::numeric_limits<double>::infinity();
  const DatasetReader c(WriteCorruptScene(File("nan_q.h5"), nan_q));
  ExpectError<InputError>([&] { c.ReadScene(1); }, {"nan_q.h5", "/scenes/000001/q", "not finite"});
}

TEST_F(DatasetTest, InvalidHeaderIsRefused) {
  DatasetHeader h = MakeHeader();
  h.joint_names.pop_back();
  ExpectError<InputError>([&] { DatasetWriter::Create(File("h.h5"), h); }, {"h.h5", "joint names"});
  h = MakeHeader();
  h.format = "wts-rollouts-0";
  std::string why;
  EXPECT_FALSE(h.IsValid(&why));
  EXPECT_NE(why.find("wts-rollouts-0"), std::string::npos) << why;
  h = MakeHeader();
  h.skill = "pour";
  ExpectError<InputError>([&] { DatasetWriter::Create(File("h.h5"), h); }, {"h.h5", "skill 'pour'"});
  h = MakeHeader("not json");
  ExpectError<InputError>([&] { DatasetWriter::Create(File("h.h5"), h); }, {"h.h5", "settings_json"});
}

// ---- files changed behind the writer's back ---------------------------------------------------------

// Opens `file` read-write, runs edit(file id), closes it.
void EditFile(const fs::path& file, const std::function<void(hid_t)>& edit) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0) << file;
  edit(f);
  ASSERT_GE(H5Fclose(f), 0);
}

// Replaces the dataset at `path` by one of file type `type`, shape `dims`, written from `data` (memory
// type `mem`) unless data is null (a declared extent with nothing stored).
void ReplaceDataset(hid_t f, const char* path, hid_t mem, hid_t type, const std::vector<hsize_t>& dims,
                    const void* data) {
  ASSERT_GE(H5Ldelete(f, path, H5P_DEFAULT), 0) << path;
  const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t d = H5Dcreate2(f, path, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(d, 0) << path;
  if (data) {
    EXPECT_GE(H5Dwrite(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), 0);
  }
  H5Dclose(d);
  H5Sclose(space);
}

// Replaces the root string attribute `name` by `value`, stored as wts stores it (fixed-length) unless
// `variable`.
void ReplaceRootString(hid_t f, const char* name, const std::string& value, bool variable = false) {
  ASSERT_GE(H5Adelete(f, name), 0) << name;
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, variable ? H5T_VARIABLE : std::max<size_t>(value.size(), 1));
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(f, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(a, 0) << name;
  const char* p = value.c_str();
  EXPECT_GE(variable ? H5Awrite(a, type, &p) : H5Awrite(a, type, value.c_str()), 0);
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
}

// The file offset of the raw data of the contiguous dataset at `path`.
haddr_t DataOffset(const fs::path& file, const char* path) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  const haddr_t offset = H5Dget_offset(d);
  H5Dclose(d);
  H5Fclose(f);
  return offset;
}

void FlipByte(const fs::path& file, haddr_t offset) {
  std::fstream io(file, std::ios::in | std::ios::out | std::ios::binary);
  io.seekg(static_cast<std::streamoff>(offset));
  const char c = static_cast<char>(io.get());
  io.seekp(static_cast<std::streamoff>(offset));
  io.put(static_cast<char>(c ^ 0x01));
}

TEST_F(DatasetTest, FractionalLabelsAreRefused) {
  const auto records = FourScenes();
  const fs::path file = WriteAll("half.h5", records, {0, 1, 2, 3});
  const std::vector<double> halves(records[0].samples.size(), 0.5);
  EditFile(file, [&](hid_t f) {
    ReplaceDataset(f, "/scenes/000000/label", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, {halves.size()},
                   halves.data());
  });
  const DatasetReader reader(file);
  ExpectError<InputError>([&] { reader.ReadScene(0); },
                          {"half.h5", "/scenes/000000/label", "expected integer values", "floating-point"});
  EXPECT_NO_THROW(reader.ReadScene(1));
}

TEST_F(DatasetTest, UnknownSkillAndNonJsonSettingsAreRefused) {
  const auto records = FourScenes();
  const fs::path pour = WriteAll("pour.h5", records, {0, 1, 2, 3});
  EditFile(pour, [&](hid_t f) { ReplaceRootString(f, "skill", "pour"); });
  ExpectError<InputError>([&] { DatasetReader reader(pour); },
                          {"pour.h5", "/@skill", "'pour'", "grasp or place"});
  const fs::path text = WriteAll("text.h5", records, {0, 1, 2, 3});
  EditFile(text, [&](hid_t f) { ReplaceRootString(f, "settings_json", "not json"); });
  ExpectError<InputError>([&] { DatasetReader reader(text); }, {"text.h5", "/@settings_json", "not a JSON"});
  // Attribute strings are fixed-length: libhdf5 reads variable-length ones from a heap it trusts (a corrupt
  // one crashed it, found by fuzz_dataset), so they are refused before any is read.
  const fs::path variable = WriteAll("variable.h5", records, {0, 1, 2, 3});
  EditFile(variable, [&](hid_t f) { ReplaceRootString(f, "skill", "grasp", /*variable=*/true); });
  ExpectError<InputError>([&] { DatasetReader reader(variable); },
                          {"variable.h5", "/@skill", "expected fixed-length strings"});
}

// The reasons are fixed-length strings: libhdf5 reads variable-length ones from global heap collections it
// trusts and that carry no checksum (corrupt ones made it crash, overflow a buffer and hang, found by the
// fuzz targets), so they are refused before any is read; so are other datatypes and widths the file cannot
// hold.
TEST_F(DatasetTest, StringsOfAnotherTypeAreRefused) {
  const auto records = FourScenes();
  const hsize_t s = records[0].samples.size();
  const fs::path variable = WriteAll("variable_rows.h5", records, {0, 1, 2, 3});
  EditFile(variable, [&](hid_t f) {
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    const std::vector<const char*> rows(s, "x");
    ReplaceDataset(f, "/scenes/000000/reason", type, type, {s}, rows.data());
    H5Tclose(type);
  });
  ExpectError<InputError>([&] { DatasetReader(variable).ReadScene(0); },
                          {"variable_rows.h5", "/scenes/000000/reason", "expected fixed-length strings"});
  const fs::path numbers = WriteAll("numbers.h5", records, {0, 1, 2, 3});
  const std::vector<int32_t> zeros(s, 0);
  EditFile(numbers, [&](hid_t f) {
    ReplaceDataset(f, "/scenes/000000/reason", H5T_NATIVE_INT32, H5T_STD_I32LE, {s}, zeros.data());
  });
  ExpectError<InputError>([&] { DatasetReader(numbers).ReadScene(0); },
                          {"numbers.h5", "/scenes/000000/reason", "expected string values"});
}

// Files in the HDF5 format before 1.8 carry no metadata checksums: refused before libhdf5 parses them (a
// corrupt attribute name made it read past a heap block, found by the fuzz targets). wts writes the 1.8
// format.
TEST_F(DatasetTest, FilesWithoutMetadataChecksumsAreRefused) {
  const auto records = FourScenes();
  const fs::path file = WriteAll("old.h5", records, {0, 1, 2, 3});
  {
    std::fstream io(file, std::ios::in | std::ios::out | std::ios::binary);
    char head[9];
    io.read(head, 9);
    ASSERT_EQ(std::string(head + 1, 3), "HDF");
    EXPECT_GE(head[8], 2) << "written with superblock version 2 or later";
    io.seekp(8);
    io.put(0);  // superblock version 0
  }
  ExpectError<InputError>([&] { DatasetReader reader(file); }, {"old.h5", "superblock version 0", "collect"});
}

TEST_F(DatasetTest, DeclaredExtentsBeyondTheFileAreRefusedBeforeAllocating) {
  const auto records = FourScenes();
  const fs::path file = WriteAll("huge.h5", records, {0, 1, 2, 3});
  EditFile(file, [&](hid_t f) {
    ReplaceDataset(f, "/scenes/000000/target_points", H5T_NATIVE_FLOAT, H5T_IEEE_F32LE, {hsize_t{1} << 40, 3},
                   nullptr);
  });
  const DatasetReader reader(file);
  ExpectError<InputError>([&] { reader.ReadScene(0); },
                          {"huge.h5", "/scenes/000000/target_points", "declares shape (1099511627776, 3)",
                           "more than the file's"});
  EXPECT_NO_THROW(reader.ReadScene(1));
}

TEST_F(DatasetTest, CorruptedPartialIsNotResumed) {
  const auto records = FourScenes();
  {
    DatasetWriter w = DatasetWriter::Create(File("run.h5"), MakeHeader());
    w.WriteScene(0, records[0]);
    w.WriteScene(1, records[1]);
  }
  const fs::path partial = File("run.h5.partial");
  fs::copy_file(partial, File("copy.h5.partial"));
  // The lowest byte of the first joint angle of scene 1: still a finite, valid value, another dataset.
  FlipByte(partial, DataOffset(partial, "/scenes/000001/q"));
  ExpectError<InputError>(
      [&] { DatasetWriter::Open(File("run.h5"), MakeHeader()); },
      {"run.h5.partial: scene 1: content does not match its checksum (corrupted .partial): "
       "delete it to start over"});
  // The same bytes, intact, resume.
  EXPECT_EQ(DatasetWriter::Open(File("copy.h5"), MakeHeader()).CompleteScenes(), (std::vector<int>{0, 1}));
}

TEST_F(DatasetTest, CorruptedFinishedSceneIsRefused) {
  const fs::path file = WriteAll("flip.h5", FourScenes(), {0, 1, 2, 3});
  FlipByte(file, DataOffset(file, "/scenes/000002/target_points"));
  const DatasetReader reader(file);
  EXPECT_NO_THROW(reader.ReadScene(1));
  ExpectError<InputError>([&] { reader.ReadScene(2); }, {"flip.h5", "scene 2", "checksum"});
}

}  // namespace
}  // namespace wts
