// HDF5 C API wrappers (see hdf5_io.h).
#include "sim/hdf5_io.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <system_error>

#include <nlohmann/json.hpp>

#include "geometry/scene.h"

namespace wts::hdf5 {
namespace fs = std::filesystem;

std::recursive_mutex& Hdf5Mutex() {
  static std::recursive_mutex mutex;
  return mutex;
}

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
  const H5S_class_t kind = H5Sget_simple_extent_type(space);
  if (kind == H5S_NO_CLASS) site.Hdf5Fail("cannot read the shape");
  if (kind == H5S_NULL) site.Fail("null dataspace (holds no value)");
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) site.Hdf5Fail("cannot read the shape");
  std::vector<hsize_t> dims(rank);
  if (rank > 0) site.Check(H5Sget_simple_extent_dims(space, dims.data(), nullptr), "cannot read the shape");
  return dims;
}

std::string ShapeText(const std::vector<hsize_t>& dims) {
  std::string s = "(";
  for (size_t i = 0; i < dims.size(); ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
  return s + ")";
}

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

// Every string is fixed-length (NUL-padded UTF-8, as long as the longest value): reading them never touches
// a heap, whose corrupt bytes libhdf5 would trust.
Handle FixedStringType(const Site& site, size_t size) {
  Handle type = site.Own(H5Tcopy(H5T_C_S1), H5Tclose, "cannot create string type");
  site.Check(H5Tset_size(type.get(), std::max<size_t>(size, 1)), "cannot create string type");
  site.Check(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), "cannot create string type");
  site.Check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "cannot create string type");
  return type;
}

void WriteStringsAttribute(hid_t loc, const Site& site, const char* name,
                           const std::vector<std::string>& values, bool scalar) {
  size_t size = 1;
  const std::vector<char> bytes = FixedStringRows(values, &size);
  Handle type = FixedStringType(site, size);
  WriteAttribute(loc, site, name, type.get(), type.get(),
                 scalar ? std::vector<hsize_t>{} : std::vector<hsize_t>{values.size()}, bytes.data());
}

void WriteStringAttribute(hid_t loc, const Site& site, const char* name, const std::string& value) {
  WriteStringsAttribute(loc, site, name, {value}, /*scalar=*/true);
}

bool Exists(hid_t loc, const char* name) {
  return H5Lexists(loc, name, H5P_DEFAULT) > 0;
}

bool HasAttribute(hid_t loc, const char* name) {
  return H5Aexists(loc, name) > 0;
}

OpenedDataset OpenDataset(hid_t group, const Site& site, const char* name) {
  if (!Exists(group, name)) site.Fail("missing dataset");
  OpenedDataset d;
  d.dset = site.Own(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose, "cannot open dataset");
  d.space = site.Own(H5Dget_space(d.dset.get()), H5Sclose, "cannot read the shape");
  d.dims = Dims(d.space.get(), site);
  return d;
}

hsize_t FileBytes(const Site& site) {
  std::error_code ec;
  const uintmax_t bytes = fs::file_size(site.file, ec);
  return ec ? 0 : static_cast<hsize_t>(bytes);
}

hsize_t CheckedCount(const Site& site, const std::vector<hsize_t>& dims, size_t file_bytes,
                     size_t mem_bytes) {
  if (file_bytes == 0 || mem_bytes == 0) site.Hdf5Fail("cannot read the datatype's size");
  if (std::find(dims.begin(), dims.end(), hsize_t{0}) != dims.end()) return 0;
  const hsize_t file_size = FileBytes(site);
  const hsize_t limit = std::min(file_size / file_bytes, kMaxReadBytes / mem_bytes);
  hsize_t n = 1;
  for (hsize_t d : dims) {
    if (n > limit / d) {
      const std::string declared =
          "declares shape " + ShapeText(dims) + " of " + std::to_string(file_bytes) + "-byte values: ";
      if (file_size / file_bytes < kMaxReadBytes / mem_bytes)
        site.Fail(declared + "more than the file's " + std::to_string(file_size) + " bytes can hold");
      site.Fail(declared + "more than the " + std::to_string(kMaxReadBytes >> 30) + " GiB one read may take");
    }
    n *= d;
  }
  return n;
}

namespace {
std::string ClassName(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER:
      return "integer";
    case H5T_FLOAT:
      return "floating-point";
    case H5T_STRING:
      return "string";
    case H5T_COMPOUND:
      return "compound";
    case H5T_ARRAY:
      return "array";
    case H5T_VLEN:
      return "variable-length sequence";
    default:
      return "class " + std::to_string(static_cast<int>(c));
  }
}
}  // namespace

Handle CheckedType(const Site& site, hid_t type, H5T_class_t expected) {
  Handle owned = site.Own(type, H5Tclose, "cannot read the datatype");
  const H5T_class_t c = H5Tget_class(owned.get());
  if (c == H5T_NO_CLASS) site.Hdf5Fail("cannot read the datatype");
  if (c != expected)
    site.Fail("expected " + ClassName(expected) + " values, got the " + ClassName(c) + " datatype");
  return owned;
}

std::vector<char> FixedStringRows(const std::vector<std::string>& strings, size_t* width) {
  *width = 1;
  for (const std::string& t : strings) *width = std::max(*width, t.size());
  std::vector<char> bytes(strings.size() * *width, '\0');
  for (size_t i = 0; i < strings.size(); ++i)
    std::copy(strings[i].begin(), strings[i].end(), bytes.begin() + i * *width);
  return bytes;
}

// The inverse of FixedStringRows: `n` rows of `width` bytes each, each string up to its first NUL.
static std::vector<std::string> SplitFixedStrings(const std::vector<char>& bytes, hsize_t n, size_t width) {
  std::vector<std::string> out(n);
  for (size_t i = 0; i < out.size(); ++i) {
    const char* begin = bytes.data() + i * width;
    out[i].assign(begin, std::find(begin, begin + width, '\0'));
  }
  return out;
}

std::vector<std::string> ReadStringRows(hid_t group, const Site& parent, const char* name, hsize_t rows) {
  const Site site = parent.At(name);
  const OpenedDataset d = OpenDataset(group, site, name);
  if (d.dims.size() != 1 || d.dims[0] != rows)
    site.Fail("expected shape (" + std::to_string(rows) + "), got " + ShapeText(d.dims));
  const Handle stored = CheckedType(site, H5Dget_type(d.dset.get()), H5T_STRING);
  if (site.Check(H5Tis_variable_str(stored.get()), "cannot read the datatype") > 0)
    site.Fail(
        "expected fixed-length strings, got variable-length ones (written by an earlier wts: collect it "
        "again)");
  const size_t width = H5Tget_size(stored.get());
  if (width == 0 || width > 4096)
    site.Fail("string width " + std::to_string(width) + ": expected 1..4096 bytes");
  CheckedCount(site, {rows, static_cast<hsize_t>(width)}, 1, 1);  // rows x width bytes: within the file
  std::vector<char> bytes(rows * width, '\0');
  if (!bytes.empty())
    site.Check(H5Dread(d.dset.get(), stored.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()),
               "cannot read strings");  // as stored: no conversion
  return SplitFixedStrings(bytes, rows, width);
}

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
  const Handle stored = CheckedType(site, H5Aget_type(attr.get()), H5T_STRING);
  if (site.Check(H5Tis_variable_str(stored.get()), "cannot read the datatype") > 0)
    site.Fail(
        "expected fixed-length strings, got variable-length ones (written by an earlier wts: collect it "
        "again)");
  const size_t size = H5Tget_size(stored.get());
  const hsize_t n = std::max<hsize_t>(count, 1);
  const hsize_t points =
      static_cast<hsize_t>(site.Check(H5Sget_simple_extent_npoints(space.get()), "cannot read the shape"));
  if (points != n) site.Fail(std::to_string(points) + " strings, expected " + std::to_string(n));
  CheckedCount(site, {n, static_cast<hsize_t>(size)}, 1, 1);  // n strings of `size` bytes: within the file
  std::vector<char> bytes(n * size, '\0');
  site.Check(H5Aread(attr.get(), stored.get(), bytes.data()),
             "cannot read strings");  // as stored: no conversion
  return SplitFixedStrings(bytes, n, size);
}

std::string ReadStringAttribute(hid_t loc, const Site& parent, const char* name) {
  return ReadStringsAttribute(loc, parent, name, 0)[0];
}

std::vector<std::string> LinkNames(hid_t group, const Site& site) {
  H5G_info_t info;
  site.Check(H5Gget_info(group, &info), "cannot list the group");
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t n = H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (n < 0) site.Hdf5Fail("cannot list the group");
    if (static_cast<hsize_t>(n) > FileBytes(site)) site.Fail("a link name longer than the file");
    std::string name(static_cast<size_t>(n) + 1, '\0');
    site.Check(
        H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT),
        "cannot list the group");
    name.resize(static_cast<size_t>(n));
    names.push_back(name);
  }
  return names;
}

Handle FileAccess(const Site& site) {
  Handle fapl = site.Own(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "cannot create file access properties");
  site.Check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG), "cannot set file access properties");
  // The 1.8 file format or later: superblock version 2 and version 2 object headers, whose metadata libhdf5
  // checksums and verifies on every read (OpenFile requires it).
  site.Check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_LATEST),
             "cannot set file access properties");
  return fapl;
}

// libhdf5 trusts the metadata of the older file format: a corrupted attribute name made it read past a heap
// block (H5MM_strdup, found by the fuzz targets). Files in the 1.8 format or later carry checksums over their
// superblock and object headers, which libhdf5 verifies before decoding them, so only those are opened; the
// superblock's version byte is read here, before libhdf5 parses anything. wts writes no user block, so the
// signature is at offset 0.
void CheckFormatVersion(const Site& site) {
  std::ifstream in(site.file, std::ios::in | std::ios::binary);
  unsigned char head[9] = {};
  in.read(reinterpret_cast<char*>(head), sizeof head);
  static const unsigned char kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  if (in.gcount() != sizeof head || std::memcmp(head, kSignature, sizeof kSignature) != 0)
    site.FileFail("not an HDF5 file written by wts (no HDF5 signature at its start)");
  if (head[8] < 2)
    site.FileFail("HDF5 superblock version " + std::to_string(head[8]) +
                  ": written in the file format before 1.8, without metadata checksums (wts writes version 2 "
                  "or later; collect the dataset again)");
}

Handle OpenFile(const Site& site, unsigned flags) {
  std::error_code ec;
  if (!fs::is_regular_file(site.file, ec)) site.FileFail("cannot read: no such file");
  CheckFormatVersion(site);
  if (H5Fis_hdf5(site.file.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    site.FileFail("not an HDF5 file");
  }
  Handle fapl = FileAccess(site);
  return site.Own(H5Fopen(site.file.c_str(), flags, fapl.get()), H5Fclose, "cannot open file");
}

bool IsSkillName(const std::string& skill) {
  return skill == ToString(Task::Grasp) || skill == ToString(Task::Place);
}

bool IsJsonObject(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  return !j.is_discarded() && j.is_object();
}

std::string Excerpt(const std::string& value) {
  return value.size() <= 40 ? value : value.substr(0, 40) + "...";
}

int ParseIndexName(const std::string& name) {
  if (name.empty() || name.size() > 9 ||
      !std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return -1;
  return std::stoi(name);
}

}  // namespace wts::hdf5
