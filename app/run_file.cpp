#include "app/run_file.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace fvpm {

namespace {

struct Ctx {
  RunFile* out;
  hid_t file;
  const std::string* path;
};

herr_t read_attr(hid_t loc, const char* name, const H5A_info_t*, void* data) {
  RunFile& rf = *static_cast<Ctx*>(data)->out;
  const hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  if (a < 0) return 0;
  const hid_t t = H5Aget_type(a);
  if (H5Tget_class(t) == H5T_STRING) {
    if (H5Tis_variable_str(t) > 0) {
      char* s = nullptr;
      const hid_t mt = H5Tcopy(H5T_C_S1);
      H5Tset_size(mt, H5T_VARIABLE);
      H5Tset_cset(mt, H5Tget_cset(t));
      if (H5Aread(a, mt, &s) >= 0 && s) {
        rf.text[name] = s;
        const hid_t sp = H5Aget_space(a);
        H5Dvlen_reclaim(mt, sp, H5P_DEFAULT, &s);
        H5Sclose(sp);
      }
      H5Tclose(mt);
    } else {
      const std::size_t n = H5Tget_size(t);
      std::string s(n, '\0');
      if (H5Aread(a, t, s.data()) >= 0) rf.text[name] = s.substr(0, s.find('\0'));
    }
  } else if (H5Tget_class(t) == H5T_FLOAT || H5Tget_class(t) == H5T_INTEGER) {
    double v = 0;
    if (H5Aread(a, H5T_NATIVE_DOUBLE, &v) >= 0) rf.number[name] = v;
  }
  H5Tclose(t);
  H5Aclose(a);
  return 0;
}

herr_t read_series(hid_t group, const char* name, const H5L_info_t*, void* data) {
  Ctx& c = *static_cast<Ctx*>(data);
  const hid_t d = H5Dopen2(group, name, H5P_DEFAULT);
  if (d < 0) return 0;
  const hid_t sp = H5Dget_space(d);
  hsize_t n = 0;
  if (H5Sget_simple_extent_ndims(sp) == 1) {
    H5Sget_simple_extent_dims(sp, &n, nullptr);
    std::vector<double> v(n);
    if (n == 0 || H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0)
      c.out->series[name] = std::move(v);
  }
  H5Sclose(sp);
  H5Dclose(d);
  return 0;
}

herr_t collect_name(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

// Opens the file read-only; the handle closes itself.
struct File {
  hid_t id;
  explicit File(const std::string& path) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (id < 0) throw std::runtime_error(path + ": cannot open as an HDF5 run file");
  }
  ~File() { H5Fclose(id); }
  File(const File&) = delete;
  File& operator=(const File&) = delete;
};

std::vector<std::string> snapshot_names(hid_t f) {
  std::vector<std::string> names;
  if (H5Lexists(f, "snapshots", H5P_DEFAULT) <= 0) return names;
  const hid_t g = H5Gopen2(f, "snapshots", H5P_DEFAULT);
  if (g < 0) return names;
  hsize_t idx = 0;
  H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_name, &names);
  H5Gclose(g);
  return names;
}

bool read_data(hid_t loc, const char* name, Snapshot::Data& out) {
  const hid_t d = H5Dopen2(loc, name, H5P_DEFAULT);
  if (d < 0) return false;
  const hid_t sp = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(sp);
  hsize_t dims[2] = {0, 1};
  bool ok = (rank == 1 || rank == 2) && H5Sget_simple_extent_dims(sp, dims, nullptr) >= 0;
  if (ok) {
    out.rows = dims[0];
    out.cols = rank == 2 ? dims[1] : 1;
    out.values.resize(out.rows * out.cols);
    ok = out.values.empty() || H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.values.data()) >= 0;
  }
  H5Sclose(sp);
  H5Dclose(d);
  return ok;
}

herr_t read_number_attr(hid_t loc, const char* name, const H5A_info_t*, void* data) {
  auto& m = *static_cast<std::map<std::string, double>*>(data);
  const hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  if (a < 0) return 0;
  const hid_t t = H5Aget_type(a);
  double v = 0;
  if ((H5Tget_class(t) == H5T_FLOAT || H5Tget_class(t) == H5T_INTEGER) && H5Aread(a, H5T_NATIVE_DOUBLE, &v) >= 0)
    m[name] = v;
  H5Tclose(t);
  H5Aclose(a);
  return 0;
}

}  // namespace

int last_snapshot_index(const std::string& path) {
  File f(path);
  int last = -1;
  for (const std::string& n : snapshot_names(f.id))
    if (n.size() == 6 && n.find_first_not_of("0123456789") == std::string::npos) last = std::max(last, std::stoi(n));
  return last;
}

Snapshot read_snapshot(const std::string& path, int index) {
  char name[32];
  std::snprintf(name, sizeof name, "/snapshots/%06d", index);
  File f(path);
  if (index < 0 || H5Lexists(f.id, "snapshots", H5P_DEFAULT) <= 0 || H5Lexists(f.id, name, H5P_DEFAULT) <= 0)
    throw std::runtime_error(path + ": no snapshot '" + name + "'");
  Snapshot snap;
  snap.index = index;
  const hid_t g = H5Gopen2(f.id, name, H5P_DEFAULT);
  if (g < 0) throw std::runtime_error(path + ": cannot open '" + name + "'");
  hsize_t idx = 0;
  H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_NATIVE, &idx, read_number_attr, &snap.attributes);
  std::vector<std::string> fields;
  idx = 0;
  H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_name, &fields);
  for (const std::string& field : fields)
    if (!read_data(g, field.c_str(), snap.fields[field])) {
      H5Gclose(g);
      throw std::runtime_error(path + ": cannot read '" + name + "/" + field + "'");
    }
  H5Gclose(g);
  if (!snap.attributes.count("time")) throw std::runtime_error(path + ": '" + name + "' has no 'time' attribute");
  return snap;
}

bool read_dataset(const std::string& path, const std::string& dataset, Snapshot::Data& out) {
  File f(path);
  // Check every prefix, so that a missing group gives false rather than an HDF5 error.
  for (std::size_t pos = dataset.find('/', 1);; pos = dataset.find('/', pos + 1)) {
    if (H5Lexists(f.id, dataset.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return false;
    if (pos == std::string::npos) break;
  }
  if (!read_data(f.id, dataset.c_str(), out)) throw std::runtime_error(path + ": cannot read '" + dataset + "'");
  return true;
}

std::string RunFile::text_or(const std::string& k, const std::string& def) const {
  const auto it = text.find(k);
  return it == text.end() ? def : it->second;
}

double RunFile::number_or(const std::string& k, double def) const {
  const auto it = number.find(k);
  return it == number.end() ? def : it->second;
}

RunFile read_run_file(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error(path + ": cannot open as an HDF5 run file");
  RunFile rf;
  Ctx ctx{&rf, f, &path};
  hsize_t idx = 0;
  H5Aiterate2(f, H5_INDEX_NAME, H5_ITER_NATIVE, &idx, read_attr, &ctx);
  if (H5Lexists(f, "series", H5P_DEFAULT) > 0) {
    const hid_t g = H5Gopen2(f, "series", H5P_DEFAULT);
    if (g >= 0) {
      idx = 0;
      H5Literate(g, H5_INDEX_NAME, H5_ITER_NATIVE, &idx, read_series, &ctx);
      H5Gclose(g);
    }
  }
  rf.has_profiles = H5Lexists(f, "profiles", H5P_DEFAULT) > 0;
  H5Fclose(f);
  if (!rf.text.count("status")) throw std::runtime_error(path + ": no 'status' attribute (not an fvpm run file)");
  return rf;
}

}  // namespace fvpm
