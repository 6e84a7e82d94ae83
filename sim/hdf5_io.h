#pragma once
// Thin RAII and error-checking wrappers over the HDF5 C API for the rollout dataset (sim/dataset.h): the
// process-wide lock, identifier owners, error sites that turn failed calls into one-line InputError/IoError
// messages, and read/write helpers for datasets, attributes, variable-length strings and files.
#include <hdf5.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/error.h"

namespace wts::hdf5 {

// The serial HDF5 library is not thread-safe: every public entry point holds this lock.
std::recursive_mutex& Hdf5Mutex();

// Takes the lock and silences HDF5's own error printing (errors become exceptions here).
class Hdf5Lock {
 public:
  Hdf5Lock() : lock_(Hdf5Mutex()) { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

 private:
  std::lock_guard<std::recursive_mutex> lock_;
};

// Owner of one HDF5 identifier: closes it with the matching H5?close.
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
std::string Hdf5Detail();

// Where an HDF5 call happens: the file and the HDF5 path, and whether a failure is bad input (reading) or a
// failed write. Every error message comes from here: "<file>: <hdf5 path>: <what>".
struct Site {
  std::filesystem::path file;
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

// ---- shapes and types ---------------------------------------------------------------------------------
Handle FixedStringType(const Site& site, size_t size);  // NUL-padded UTF-8 strings of max(size, 1) bytes
Handle Space(const Site& site, const std::vector<hsize_t>& dims);  // empty dims = scalar
hsize_t Count(const std::vector<hsize_t>& dims);                   // product of the dims
std::vector<hsize_t> Dims(hid_t space, const Site& site);
std::string ShapeText(const std::vector<hsize_t>& dims);  // "(3, 4)"

// ---- writing ------------------------------------------------------------------------------------------
// A dataset (named by the last component of site.path) or attribute of `dims` (empty = scalar) written
// from `data` (memory type `mem`, file type `file`).
void WriteDataset(hid_t loc, const Site& site, hid_t mem, hid_t file, const std::vector<hsize_t>& dims,
                  const void* data);
void WriteAttribute(hid_t loc, const Site& site, const char* name, hid_t mem, hid_t file,
                    const std::vector<hsize_t>& dims, const void* data);
// String attributes are fixed-length, NUL-padded UTF-8 (no heap: see ReadStringsAttribute); `scalar` gives a
// scalar dataspace (one value), else one of values.size().
void WriteStringsAttribute(hid_t loc, const Site& site, const char* name,
                           const std::vector<std::string>& values, bool scalar = false);
void WriteStringAttribute(hid_t loc, const Site& site, const char* name, const std::string& value);

template <typename T>
void WriteScalarAttribute(hid_t loc, const Site& site, const char* name, hid_t mem, hid_t file, T value) {
  WriteAttribute(loc, site, name, mem, file, {}, &value);
}

// ---- reading ------------------------------------------------------------------------------------------
bool Exists(hid_t loc, const char* name);
bool HasAttribute(hid_t loc, const char* name);

// Opens dataset `name` of `group` (site: its path) with its dataspace and shape.
struct OpenedDataset {
  Handle dset, space;
  std::vector<hsize_t> dims;
};
OpenedDataset OpenDataset(hid_t group, const Site& site, const char* name);

// A corrupt file can declare any extent: no single read may need more memory than this.
inline constexpr hsize_t kMaxReadBytes = hsize_t{2} << 30;  // 2 GiB

// The size of site.file in bytes.
hsize_t FileBytes(const Site& site);
// The element count of `dims`, refused (InputError naming site and the declared shape) when the file cannot
// hold that many elements of `file_bytes` each (>= 1) or when their `mem_bytes`-sized copies would exceed
// kMaxReadBytes: checked before anything is allocated.
hsize_t CheckedCount(const Site& site, const std::vector<hsize_t>& dims, size_t file_bytes, size_t mem_bytes);
// The datatype `type` (owned here) of a dataset or attribute, refused unless of class `expected`
// (H5T_INTEGER, H5T_FLOAT, H5T_STRING): a float stored where integers belong is not silently truncated.
Handle CheckedType(const Site& site, hid_t type, H5T_class_t expected);

// The HDF5 class an arithmetic T is read from.
template <typename T>
constexpr H5T_class_t ClassOf() {
  static_assert(std::is_arithmetic_v<T>);
  return std::is_floating_point_v<T> ? H5T_FLOAT : H5T_INTEGER;
}

// Reads the dataset `name` of `group` into a flat row-major vector. `trailing` are the required sizes of
// every dimension but the first (the row count, returned in *rows); `shape` names them in the message.
template <typename T>
std::vector<T> ReadRows(hid_t group, const Site& parent, const char* name, hid_t mem,
                        const std::vector<hsize_t>& trailing, const std::string& shape, hsize_t* rows) {
  const Site site = parent.At(name);
  const OpenedDataset d = OpenDataset(group, site, name);
  const std::vector<hsize_t>& dims = d.dims;
  if (dims.size() != trailing.size() + 1 || !std::equal(trailing.begin(), trailing.end(), dims.begin() + 1))
    site.Fail("expected shape " + shape + ", got " + ShapeText(dims));
  const Handle type = CheckedType(site, H5Dget_type(d.dset.get()), ClassOf<T>());
  const hsize_t n = CheckedCount(site, dims, H5Tget_size(type.get()), sizeof(T));
  *rows = dims[0];
  std::vector<T> data(n);
  if (!data.empty())
    site.Check(H5Dread(d.dset.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "cannot read");
  return data;
}

// The 1-D string dataset `name` of `group`, which must have `rows` entries: fixed-length strings (NUL-padded
// to the dataset's width), read as stored. Variable-length strings are refused: libhdf5 reads them from
// global heap collections it trusts and that carry no checksum (corrupt ones made it crash, overflow and
// hang, found by the fuzz targets).
std::vector<std::string> ReadStringRows(hid_t group, const Site& parent, const char* name, hsize_t rows);
// The rows as `WriteDataset` takes them: `strings` NUL-padded to `*width` bytes each (at least 1).
std::vector<char> FixedStringRows(const std::vector<std::string>& strings, size_t* width);

// Attribute `name` of `loc`: checks it exists and has `count` elements (0 = scalar, which may also be
// stored as one element of rank 1).
Handle OpenAttribute(hid_t loc, const Site& site, const char* name, hsize_t count, Handle* space);
// Fixed-length strings only: libhdf5 reads variable-length attribute strings from a global heap whose bytes
// it trusts (a corrupt one crashed it), and an attribute's stored bytes cannot be checked beforehand.
std::vector<std::string> ReadStringsAttribute(hid_t loc, const Site& parent, const char* name, hsize_t count);
std::string ReadStringAttribute(hid_t loc, const Site& parent, const char* name);

template <typename T>
T ReadScalarAttribute(hid_t loc, const Site& parent, const char* name, hid_t mem) {
  const Site site = parent.At("@" + std::string(name));
  Handle space;
  Handle attr = OpenAttribute(loc, site, name, 0, &space);
  CheckedType(site, H5Aget_type(attr.get()), ClassOf<T>());
  T value{};
  site.Check(H5Aread(attr.get(), mem, &value), "cannot read attribute");
  return value;
}

// The names of the links in `group`, in name order.
std::vector<std::string> LinkNames(hid_t group, const Site& site);

// ---- shared by the record files (rollout datasets, demonstrations) -------------------------------------
bool IsSkillName(const std::string& skill);     // "grasp" | "place"
bool IsJsonObject(const std::string& text);     // parses as a JSON object
std::string Excerpt(const std::string& value);  // the first 40 characters of a value read, for a message
int ParseIndexName(const std::string& name);    // "000042" -> 42; -1 for a name that is not an index

// ---- files --------------------------------------------------------------------------------------------
// File access: H5F_CLOSE_STRONG so H5Fclose really closes (and flushes) the file even if some object
// handle were still open. Default (earliest) format bounds: no superblock "open for writing" flag that would
// stop a crashed .partial from being reopened.
Handle FileAccess(const Site& site);
// Opens site.file (InputError naming it if missing, not HDF5 or with corrupt string heaps) with H5Fopen
// `flags`.
Handle OpenFile(const Site& site, unsigned flags);

}  // namespace wts::hdf5
