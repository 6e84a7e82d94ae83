#include "sim/dataset.h"

#include <fcntl.h>
#include <unistd.h>

#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <functional>
#include <mutex>
#include <set>
#include <utility>

#include "geometry/error.h"
#include "geometry/rng.h"

namespace wts {
namespace fs = std::filesystem;
namespace {

// The serial HDF5 library is not thread-safe: every public entry point holds this lock.
std::recursive_mutex& Hdf5Mutex() {
  static std::recursive_mutex mutex;
  return mutex;
}

// Takes the lock and silences HDF5's own error printing (errors become exceptions here).
class Hdf5Lock {
 public:
  Hdf5Lock() : lock_(Hdf5Mutex()) { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

 private:
  std::lock_guard<std::recursive_mutex> lock_;
};

// Owner of one HDF5 identifier (STYLE.md item 12): closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)), closer_(other.closer_) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      Reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
      closer_ = other.closer_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { Reset(); }

  hid_t get() const { return id_; }
  hid_t Release() { return std::exchange(id_, H5I_INVALID_HID); }
  void Reset() {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = H5I_INVALID_HID;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// The innermost HDF5 error description ("unable to open file", ...), for the one-line messages.
std::string Hdf5Detail() {
  std::string detail;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned, const H5E_error2_t* e, void* out) -> herr_t {
        auto* s = static_cast<std::string*>(out);
        if (s->empty() && e && e->desc) *s = e->desc;
        return 0;
      },
      &detail);
  H5Eclear2(H5E_DEFAULT);
  return detail;
}

// Where an HDF5 call happens: the file and the HDF5 path, and whether a failure is bad input (reading) or a
// failed write. Every error message comes from here: "<file>: <hdf5 path>: <what>".
struct Site {
  fs::path file;
  std::string path;  // "/", "/scenes/000002/q", ...
  bool writing = false;

  Site At(const std::string& child) const {
    Site s = *this;
    s.path = (path == "/" ? "" : path) + "/" + child;
    return s;
  }
  std::string Message(const std::string& what) const { return file.string() + ": " + path + ": " + what; }
  [[noreturn]] void Fail(const std::string& what) const { throw InputError(Message(what)); }
  // An error about the whole file, or whose text already names the HDF5 path.
  [[noreturn]] void FileFail(const std::string& what) const { throw InputError(file.string() + ": " + what); }
  // A failed HDF5 call: IoError when writing, InputError when reading.
  [[noreturn]] void Hdf5Fail(const std::string& what) const {
    const std::string detail = Hdf5Detail();
    const std::string m = Message(what + (detail.empty() ? "" : " (HDF5: " + detail + ")"));
    if (writing) throw IoError(m);
    throw InputError(m);
  }
  // Any HDF5 return value (hid_t, herr_t, htri_t, ssize_t): negative = failure.
  template <typename T>
  T Check(T status, const char* what) const {
    if (status < 0) Hdf5Fail(what);
    return status;
  }
  Handle Own(hid_t id, Handle::Closer closer, const char* what) const {
    return Handle(Check(id, what), closer);
  }
};

Handle VlenStringType(const Site& site) {
  Handle type = site.Own(H5Tcopy(H5T_C_S1), H5Tclose, "cannot create string type");
  site.Check(H5Tset_size(type.get(), H5T_VARIABLE), "cannot create string type");
  site.Check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "cannot create string type");
  return type;
}

Handle Space(const Site& site, const std::vector<hsize_t>& dims) {
  if (dims.empty()) return site.Own(H5Screate(H5S_SCALAR), H5Sclose, "cannot create dataspace");
  return site.Own(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
                  "cannot create dataspace");
}

hsize_t Count(const std::vector<hsize_t>& dims) {
  hsize_t n = 1;
  for (hsize_t d : dims) n *= d;
  return n;
}

std::vector<hsize_t> Dims(hid_t space, const Site& site) {
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) site.Hdf5Fail("cannot read the shape");
  std::vector<hsize_t> dims(rank);
  if (rank > 0) site.Check(H5Sget_simple_extent_dims(space, dims.data(), nullptr), "cannot read the shape");
  return dims;
}

// ---- writing ----------------------------------------------------------------------------------------

// A dataset or attribute of `dims` (empty = scalar) written from `data` (memory type `mem`, file type
// `file`).
void WriteDataset(hid_t loc, const Site& site, hid_t mem, hid_t file, const std::vector<hsize_t>& dims,
                  const void* data) {
  Handle space = Space(site, dims);
  Handle dset = site.Own(H5Dcreate2(loc, site.path.substr(site.path.rfind('/') + 1).c_str(), file,
                                    space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                         H5Dclose, "cannot create dataset");
  if (Count(dims) > 0)
    site.Check(H5Dwrite(dset.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "cannot write");
}

void WriteAttribute(hid_t loc, const Site& site, const char* name, hid_t mem, hid_t file,
                    const std::vector<hsize_t>& dims, const void* data) {
  const Site at = site.At("@" + std::string(name));
  Handle space = Space(at, dims);
  Handle attr = at.Own(H5Acreate2(loc, name, file, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                       "cannot create attribute");
  at.Check(H5Awrite(attr.get(), mem, data), "cannot write attribute");
}

std::vector<const char*> CStrings(const std::vector<std::string>& strings) {
  std::vector<const char*> out;
  out.reserve(strings.size());
  for (const auto& s : strings) out.push_back(s.c_str());
  return out;
}

void WriteStringAttribute(hid_t loc, const Site& site, const char* name, const std::string& value) {
  Handle type = VlenStringType(site);
  const char* p = value.c_str();
  WriteAttribute(loc, site, name, type.get(), type.get(), {}, &p);
}

template <typename T>
void WriteScalarAttribute(hid_t loc, const Site& site, const char* name, hid_t mem, hid_t file, T value) {
  WriteAttribute(loc, site, name, mem, file, {}, &value);
}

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
  Handle type = VlenStringType(site);
  const std::vector<const char*> reasons = CStrings(reason);
  WriteDataset(group, site.At("reason"), type.get(), type.get(), {s}, reasons.data());
}

// ---- reading ----------------------------------------------------------------------------------------

bool Exists(hid_t loc, const char* name) {
  return H5Lexists(loc, name, H5P_DEFAULT) > 0;
}
bool HasAttribute(hid_t loc, const char* name) {
  return H5Aexists(loc, name) > 0;
}

std::string ShapeText(const std::vector<hsize_t>& dims) {
  std::string s = "(";
  for (size_t i = 0; i < dims.size(); ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
  return s + ")";
}

// Reads the dataset `name` of `group` into a flat row-major vector. `trailing` are the required sizes of
// every dimension but the first (the row count, returned in *rows); `shape` names them in the message.
// Opens dataset `name` of `group` (site: its path) with its dataspace and shape.
struct OpenedDataset {
  Handle dset, space;
  std::vector<hsize_t> dims;
};
OpenedDataset OpenDataset(hid_t group, const Site& site, const char* name) {
  if (!Exists(group, name)) site.Fail("missing dataset");
  OpenedDataset d;
  d.dset = site.Own(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose, "cannot open dataset");
  d.space = site.Own(H5Dget_space(d.dset.get()), H5Sclose, "cannot read the shape");
  d.dims = Dims(d.space.get(), site);
  return d;
}

template <typename T>
std::vector<T> ReadRows(hid_t group, const Site& parent, const char* name, hid_t mem,
                        const std::vector<hsize_t>& trailing, const std::string& shape, hsize_t* rows) {
  const Site site = parent.At(name);
  const OpenedDataset d = OpenDataset(group, site, name);
  const std::vector<hsize_t>& dims = d.dims;
  if (dims.size() != trailing.size() + 1 || !std::equal(trailing.begin(), trailing.end(), dims.begin() + 1))
    site.Fail("expected shape " + shape + ", got " + ShapeText(dims));
  *rows = dims[0];
  std::vector<T> data(Count(dims));
  if (!data.empty())
    site.Check(H5Dread(d.dset.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "cannot read");
  return data;
}

// Reads `n` variable-length strings with `read(type, buffer)` and frees HDF5's copies.
std::vector<std::string> ReadVlenStrings(const Site& site, hid_t space, size_t n,
                                         const std::function<herr_t(hid_t, void*)>& read) {
  Handle type = VlenStringType(site);
  std::vector<char*> raw(n, nullptr);
  if (n > 0) site.Check(read(type.get(), raw.data()), "cannot read strings");
  std::vector<std::string> out(n);
  for (size_t i = 0; i < n; ++i) out[i] = raw[i] ? raw[i] : "";
#if H5_VERSION_GE(1, 12, 0)
  if (n > 0) H5Treclaim(type.get(), space, H5P_DEFAULT, raw.data());
#else
  if (n > 0) H5Dvlen_reclaim(type.get(), space, H5P_DEFAULT, raw.data());
#endif
  return out;
}

std::vector<std::string> ReadStringRows(hid_t group, const Site& parent, const char* name, hsize_t rows) {
  const Site site = parent.At(name);
  const OpenedDataset d = OpenDataset(group, site, name);
  if (d.dims.size() != 1 || d.dims[0] != rows)
    site.Fail("expected shape (" + std::to_string(rows) + "), got " + ShapeText(d.dims));
  return ReadVlenStrings(site, d.space.get(), rows, [&](hid_t type, void* buf) {
    return H5Dread(d.dset.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
  });
}

// Attribute `name` of `loc`: checks it exists and has `count` elements (0 = scalar).
Handle OpenAttribute(hid_t loc, const Site& site, const char* name, hsize_t count, Handle* space) {
  if (!HasAttribute(loc, name)) site.Fail("missing attribute");
  Handle attr = site.Own(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose, "cannot open attribute");
  *space = site.Own(H5Aget_space(attr.get()), H5Sclose, "cannot read the attribute's shape");
  const std::vector<hsize_t> dims = Dims(space->get(), site);
  const bool ok = count == 0 ? dims.empty() || Count(dims) == 1 : dims.size() == 1 && dims[0] == count;
  if (!ok)
    site.Fail("expected " + (count == 0 ? std::string("a scalar") : std::to_string(count) + " values") +
              ", got shape " + ShapeText(dims));
  return attr;
}

std::vector<std::string> ReadStringsAttribute(hid_t loc, const Site& parent, const char* name,
                                              hsize_t count) {
  const Site site = parent.At("@" + std::string(name));
  Handle space;
  Handle attr = OpenAttribute(loc, site, name, count, &space);
  return ReadVlenStrings(site, space.get(), std::max<hsize_t>(count, 1),
                         [&](hid_t type, void* buf) { return H5Aread(attr.get(), type, buf); });
}

std::string ReadStringAttribute(hid_t loc, const Site& parent, const char* name) {
  return ReadStringsAttribute(loc, parent, name, 0)[0];
}

template <typename T>
T ReadScalarAttribute(hid_t loc, const Site& parent, const char* name, hid_t mem) {
  const Site site = parent.At("@" + std::string(name));
  Handle space;
  Handle attr = OpenAttribute(loc, site, name, 0, &space);
  T value{};
  site.Check(H5Aread(attr.get(), mem, &value), "cannot read attribute");
  return value;
}

// The root attributes, checked (nq is read before joint_names, whose count it gives).
DatasetHeader ReadHeader(hid_t file, const Site& root) {
  DatasetHeader h;
  h.format = ReadStringAttribute(file, root, "format");
  if (h.format != kDatasetFormat)
    root.At("@format").Fail("format '" + h.format + "', expected '" + kDatasetFormat + "'");
  h.skill = ReadStringAttribute(file, root, "skill");
  h.robot = ReadStringAttribute(file, root, "robot");
  h.nq = ReadScalarAttribute<int32_t>(file, root, "nq", H5T_NATIVE_INT32);
  if (h.nq <= 0) root.At("@nq").Fail("nq " + std::to_string(h.nq) + " must be positive");
  h.joint_names = ReadStringsAttribute(file, root, "joint_names", static_cast<hsize_t>(h.nq));
  h.settings_json = ReadStringAttribute(file, root, "settings_json");
  std::string why;
  if (!h.IsValid(&why)) root.Fail(why);
  return h;
}

void WriteHeader(hid_t file, const Site& root, const DatasetHeader& h) {
  WriteStringAttribute(file, root, "format", h.format);
  WriteStringAttribute(file, root, "skill", h.skill);
  WriteStringAttribute(file, root, "robot", h.robot);
  WriteScalarAttribute<int32_t>(file, root, "nq", H5T_NATIVE_INT32, H5T_STD_I32LE, h.nq);
  Handle type = VlenStringType(root);
  const std::vector<const char*> names = CStrings(h.joint_names);
  WriteAttribute(file, root, "joint_names", type.get(), type.get(), {names.size()}, names.data());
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

// File access: H5F_CLOSE_STRONG so H5Fclose really closes (and flushes) the file even if some object
// handle were still open. Default (earliest) format bounds: no superblock "open for writing" flag that would
// stop a crashed .partial from being reopened.
Handle FileAccess(const Site& site) {
  Handle fapl = site.Own(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "cannot create file access properties");
  site.Check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG), "cannot set file access properties");
  return fapl;
}

Handle OpenFile(const Site& site, unsigned flags) {
  std::error_code ec;
  if (!fs::is_regular_file(site.file, ec)) site.FileFail("cannot read: no such file");
  if (H5Fis_hdf5(site.file.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    site.FileFail("not an HDF5 file");
  }
  Handle fapl = FileAccess(site);
  return site.Own(H5Fopen(site.file.c_str(), flags, fapl.get()), H5Fclose, "cannot open file");
}

// "000042" -> 42; -1 for a name that is not a scene index.
int ParseSceneName(const std::string& name) {
  if (name.empty() || name.size() > 9 ||
      !std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return -1;
  return std::stoi(name);
}

std::vector<std::string> LinkNames(hid_t group, const Site& site) {
  H5G_info_t info;
  site.Check(H5Gget_info(group, &info), "cannot list the group");
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t n = H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (n < 0) site.Hdf5Fail("cannot list the group");
    std::string name(static_cast<size_t>(n) + 1, '\0');
    site.Check(
        H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT),
        "cannot list the group");
    name.resize(static_cast<size_t>(n));
    names.push_back(name);
  }
  return names;
}

void SyncFile(const fs::path& file) {
  const int fd = ::open(file.c_str(), O_RDONLY);
  if (fd < 0) throw IoError(file.string() + ": cannot open to sync");
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) throw IoError(file.string() + ": fsync failed");
}

// ---- hashing (for the fingerprints) ---------------------------------------------------------------

class Hasher {
 public:
  explicit Hasher(uint64_t tag) : h_(Mix64(tag)) {}
  void Add(uint64_t v) { h_ = Mix64(h_ ^ Mix64(v)); }
  void Add(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    Add(bits);
  }
  void Add(float v) {
    uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    Add(static_cast<uint64_t>(bits));
  }
  void Add(const std::string& s) {
    Add(static_cast<uint64_t>(s.size()));
    for (unsigned char c : s) Add(static_cast<uint64_t>(c));
  }
  void Add(const std::vector<Eigen::Vector3f>& points) {
    Add(static_cast<uint64_t>(points.size()));
    for (const auto& p : points)
      for (int i = 0; i < 3; ++i) Add(p[i]);
  }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_;
};

}  // namespace

// ---- validation -------------------------------------------------------------------------------------

bool DatasetHeader::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (format != kDatasetFormat) return fail("format '" + format + "', expected '" + kDatasetFormat + "'");
  if (skill.empty()) return fail("skill is empty");
  if (robot.empty()) return fail("robot is empty");
  if (nq <= 0) return fail("nq " + std::to_string(nq) + " must be positive");
  if (joint_names.size() != static_cast<size_t>(nq))
    return fail(std::to_string(joint_names.size()) + " joint names for nq " + std::to_string(nq));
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
  Hasher h(0x6865616465720001ull);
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
  Hasher h(0x7363656e65000001ull);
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
  Hasher h(Fingerprint(header));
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
      const int index = ParseSceneName(name);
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
  std::error_code ec;
  fs::rename(root.file, w.path, ec);
  if (ec)
    throw IoError(w.path.string() + ": cannot rename " + root.file.string() + " into place: " + ec.message());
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
  const std::string name = site.path.substr(site.path.rfind('/') + 1);
  if (!Exists(r.scenes.get(), name.c_str())) site.Fail("missing group");
  Handle group = site.Own(H5Gopen2(r.scenes.get(), name.c_str(), H5P_DEFAULT), H5Gclose, "cannot open group");
  const hid_t g = group.get();
  if (!HasAttribute(g, "complete")) site.Fail("incomplete scene (no 'complete' attribute)");

  SceneRecord record;
  record.scene_seed = ReadScalarAttribute<uint64_t>(g, site, "scene_seed", H5T_NATIVE_UINT64);
  record.env = ReadScalarAttribute<int32_t>(g, site, "env", H5T_NATIVE_INT32);
  const std::string task = ReadStringAttribute(g, site, "task");
  if (task != ToString(Task::Grasp) && task != ToString(Task::Place))
    site.At("@task").Fail("task '" + task + "': expected grasp or place");
  record.task = ParseTask(task);

  hsize_t rows = 0;
  const std::pair<const char*, std::vector<Eigen::Vector3f>*> clouds[] = {
      {"target_points", &record.target_points}, {"obstacle_points", &record.obstacle_points}};
  for (const auto& [cloud, points] : clouds) {
    const std::vector<float> flat = ReadRows<float>(g, site, cloud, H5T_NATIVE_FLOAT, {3}, "(N, 3)", &rows);
    points->resize(rows);
    for (hsize_t i = 0; i < rows; ++i)
      (*points)[i] = Eigen::Vector3f(flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]);
  }

  hsize_t c = 0;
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
  record.cuboids.resize(c);
  for (hsize_t k = 0; k < c; ++k) {
    Cuboid& b = record.cuboids[k];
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

  hsize_t s = 0;
  const auto nq = static_cast<hsize_t>(r.header.nq);
  const auto q =
      ReadRows<double>(g, site, "q", H5T_NATIVE_DOUBLE, {nq}, "(S, " + std::to_string(nq) + ")", &s);
  const auto labels = ReadRows<int8_t>(g, site, "label", H5T_NATIVE_INT8, {},
                                       "(" + std::to_string(s) + ") (one per q)", &rows);
  if (rows != s)
    site.At("label").Fail(std::to_string(rows) + " labels for " + std::to_string(s) + " rows of q");
  const std::vector<std::string> reasons = ReadStringRows(g, site, "reason", s);
  record.samples.resize(s);
  for (hsize_t i = 0; i < s; ++i) {
    Sample& sample = record.samples[i];
    sample.q = Eigen::Map<const Eigen::VectorXd>(q.data() + i * nq, static_cast<Eigen::Index>(nq));
    sample.label = labels[i];
    sample.reason = reasons[i];
  }

  std::string why;
  if (!IsValidRecord(record, r.header.nq, index, &why)) site.FileFail(why);
  return record;
}

}  // namespace wts
