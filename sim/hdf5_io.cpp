// HDF5 C API wrappers (see hdf5_io.h).
#include "sim/hdf5_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <system_error>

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

void SyncFile(const fs::path& file) {
  const int fd = ::open(file.c_str(), O_RDONLY);
  if (fd < 0) throw IoError(file.string() + ": cannot open to sync");
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) throw IoError(file.string() + ": fsync failed");
}

}  // namespace wts::hdf5
