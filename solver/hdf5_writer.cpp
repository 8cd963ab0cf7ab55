// HDF5 run-file writer (HDF5 C API). See hdf5_writer.hpp for the schema.
//
// Every public call runs one "session": open the file, do the work, flush, close.
// All HDF5 identifiers are owned by Handle objects, so an exception closes whatever
// is still open (the file handle is always declared first and therefore closed last).
// On the normal path every close is done explicitly and its return value checked.
#include "solver/hdf5_writer.hpp"

#include <hdf5.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <thread>
#include <cstdio>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string_view>

namespace fvpm {
namespace {

constexpr hsize_t kSeriesChunk = 256;

// Turns off HDF5's automatic printing of its error stack (once per process).
void silence_hdf5_errors() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

// Description of the innermost entry of the current HDF5 error stack ("" if none).
std::string hdf5_error_detail() {
  std::string detail;
  auto walker = [](unsigned n, const H5E_error2_t* err, void* data) -> herr_t {
    if (n == 0 && err != nullptr && err->desc != nullptr) *static_cast<std::string*>(data) = err->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, walker, &detail);
  return detail;
}

using Closer = herr_t (*)(hid_t);

// Owning wrapper for one HDF5 identifier.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& other) noexcept : id_(other.id_), closer_(other.closer_) { other.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      release();
      id_ = other.id_;
      closer_ = other.closer_;
      other.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  ~Handle() { release(); }

  hid_t get() const { return id_; }

  // Closes now; returns the closer's result (0 if nothing was open).
  herr_t close() {
    herr_t status = 0;
    if (id_ >= 0) status = closer_(id_);
    id_ = H5I_INVALID_HID;
    return status;
  }

 private:
  void release() noexcept {
    if (id_ >= 0) closer_(id_);  // error path: result deliberately ignored
    id_ = H5I_INVALID_HID;
  }

  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// One open/work/flush/close cycle on the run file.
class Session {
 public:
  enum class Mode { create, open };

  Session(const std::string& path, Mode mode) : path_(path) {
    silence_hdf5_errors();
    if (mode == Mode::create) {
      file_ = handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, "cannot create file");
      return;
    }
    // A reader holding the file open (h5py, a plotting script) keeps an HDF5 file lock, and a
    // plain open for writing fails at once, which would stop the run. Wait up to ~3 s for it to
    // close the file, then write without taking the lock (the reader may then see a changing
    // file; the run and its data are unaffected).
    hid_t id = H5I_INVALID_HID;
    for (int attempt = 0; attempt < 30 && id < 0; ++attempt) {
      id = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
      if (id < 0 && std::filesystem::exists(path)) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      else break;
    }
    if (id < 0 && std::filesystem::exists(path)) {
      Handle fapl = handle(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "cannot create file access property list");
      ok(H5Pset_file_locking(fapl.get(), false, true), "cannot disable file locking");
      id = H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get());
      static std::once_flag warned;
      if (id >= 0)
        std::call_once(warned, [&] {
          std::fprintf(stderr, "\nfvpm: warning: %s is held open by another process; writing without the HDF5 file lock\n",
                       path.c_str());
        });
    }
    file_ = handle(id, H5Fclose, "cannot open file for writing");
  }

  hid_t file() const { return file_.get(); }

  [[noreturn]] void fail(const std::string& what) const {
    const std::string detail = hdf5_error_detail();
    throw std::runtime_error(path_ + ": " + what + (detail.empty() ? "" : " (HDF5: " + detail + ")"));
  }

  Handle handle(hid_t id, Closer closer, const std::string& what) const {
    if (id < 0) fail(what);
    return Handle(id, closer);
  }

  void ok(herr_t status, const std::string& what) const {
    if (status < 0) fail(what);
  }

  bool tri(htri_t result, const std::string& what) const {
    if (result < 0) fail(what);
    return result > 0;
  }

  void close(Handle& h, const std::string& what) const { ok(h.close(), "cannot close " + what); }

  // Flushes and closes the file; call after every other handle is closed.
  void finish() {
    ok(H5Fflush(file_.get(), H5F_SCOPE_LOCAL), "cannot flush file");
    ok(file_.close(), "cannot close file");
  }

  // Link creation property list that creates missing intermediate groups, UTF-8 names.
  Handle link_props() const {
    Handle lcpl = handle(H5Pcreate(H5P_LINK_CREATE), H5Pclose, "cannot create link property list");
    ok(H5Pset_create_intermediate_group(lcpl.get(), 1), "cannot set intermediate group creation");
    ok(H5Pset_char_encoding(lcpl.get(), H5T_CSET_UTF8), "cannot set link name encoding");
    return lcpl;
  }

  // Does the object at an absolute path exist? Checks each prefix so that missing
  // intermediate groups give "false" rather than an error.
  bool exists(const std::string& abs_path) const {
    std::size_t pos = 0;
    while (pos != std::string::npos) {
      pos = abs_path.find('/', pos + 1);
      const std::string prefix = abs_path.substr(0, pos);
      if (!tri(H5Lexists(file(), prefix.c_str(), H5P_DEFAULT), "cannot check whether '" + prefix + "' exists"))
        return false;
    }
    return true;
  }

  // Removes the link at abs_path if present. If must_be_dataset, refuses to remove anything else.
  void remove_if_exists(const std::string& abs_path, bool must_be_dataset) const {
    if (!exists(abs_path)) return;
    if (must_be_dataset) {
      Handle obj = handle(H5Oopen(file(), abs_path.c_str(), H5P_DEFAULT), H5Oclose, "cannot open '" + abs_path + "'");
      const H5I_type_t type = H5Iget_type(obj.get());
      if (type == H5I_BADID) fail("cannot get the object type of '" + abs_path + "'");
      close(obj, "'" + abs_path + "'");
      if (type != H5I_DATASET) fail("'" + abs_path + "' exists and is not a dataset; refusing to replace it");
    }
    ok(H5Ldelete(file(), abs_path.c_str(), H5P_DEFAULT), "cannot delete existing '" + abs_path + "'");
  }

  // Creates or replaces attribute `name` on the object `loc`.
  void write_attribute(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type, const void* value) const {
    const std::string what = "attribute '" + name + "'";
    if (tri(H5Aexists(loc, name.c_str()), "cannot check whether " + what + " exists"))
      ok(H5Adelete(loc, name.c_str()), "cannot delete existing " + what);
    Handle space = handle(H5Screate(H5S_SCALAR), H5Sclose, "cannot create dataspace for " + what);
    Handle attr = handle(H5Acreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                         "cannot create " + what);
    ok(H5Awrite(attr.get(), mem_type, value), "cannot write " + what);
    close(attr, what);
    close(space, "dataspace of " + what);
  }

  void write_string_attribute(hid_t loc, const std::string& name, const std::string& value) const {
    // Variable-length UTF-8 string: h5py returns it as str, and long text (the case file)
    // lives on the global heap rather than in the object header.
    Handle type = handle(H5Tcopy(H5T_C_S1), H5Tclose, "cannot create string type");
    ok(H5Tset_size(type.get(), H5T_VARIABLE), "cannot set string type size");
    ok(H5Tset_cset(type.get(), H5T_CSET_UTF8), "cannot set string type encoding");
    const char* text = value.c_str();
    write_attribute(loc, name, type.get(), type.get(), &text);
    close(type, "string type");
  }

  void write_double_attribute(hid_t loc, const std::string& name, double value) const {
    write_attribute(loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
  }

  // Creates dataset `name` (relative to loc, or absolute) holding the field's doubles.
  void write_field(hid_t loc, const std::string& name, const Field& field, hid_t lcpl) const {
    const std::string what = "dataset '" + name + "'";
    const hsize_t dims[2] = {static_cast<hsize_t>(field.rows), static_cast<hsize_t>(field.cols)};
    const int rank = field.cols == 1 ? 1 : 2;
    Handle space = handle(H5Screate_simple(rank, dims, nullptr), H5Sclose, "cannot create dataspace for " + what);
    Handle dset = handle(H5Dcreate2(loc, name.c_str(), H5T_IEEE_F64LE, space.get(), lcpl, H5P_DEFAULT, H5P_DEFAULT),
                         H5Dclose, "cannot create " + what);
    if (field.rows * field.cols > 0)
      ok(H5Dwrite(dset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, field.data), "cannot write " + what);
    close(dset, what);
    close(space, "dataspace of " + what);
  }

 private:
  std::string path_;
  Handle file_;
};

[[noreturn]] void fail_early(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

// A single link name: non-empty, no '/', no NUL, not ".".
bool valid_link_name(std::string_view name) {
  return !name.empty() && name != "." && name.find('/') == std::string_view::npos &&
         name.find('\0') == std::string_view::npos;
}

void check_field(const std::string& path, const std::string& label, const Field& field) {
  if (field.cols == 0) fail_early(path, label + ": cols must be at least 1");
  if (field.rows > std::numeric_limits<std::size_t>::max() / field.cols)
    fail_early(path, label + ": rows x cols overflows");
  if (field.rows > 0 && field.data == nullptr) fail_early(path, label + ": data is null");
}

}  // namespace

RunWriter::RunWriter(std::string path, const std::vector<std::pair<std::string, std::string>>& root_attributes)
    : path_(std::move(path)) {
  Session s(path_, Session::Mode::create);
  for (const auto& [name, value] : root_attributes) s.write_string_attribute(s.file(), name, value);
  Handle lcpl = s.link_props();
  for (const char* group : {"/snapshots", "/series"}) {
    Handle g = s.handle(H5Gcreate2(s.file(), group, lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                        std::string("cannot create group '") + group + "'");
    s.close(g, std::string("group '") + group + "'");
  }
  s.close(lcpl, "link property list");
  s.finish();
}

namespace {
herr_t collect_name(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

// Names of the links in the group at abs_path (empty if the group does not exist).
std::vector<std::string> link_names(const Session& s, const std::string& abs_path) {
  std::vector<std::string> names;
  if (!s.exists(abs_path)) return names;
  Handle g = s.handle(H5Gopen2(s.file(), abs_path.c_str(), H5P_DEFAULT), H5Gclose, "cannot open group '" + abs_path + "'");
  hsize_t idx = 0;
  s.ok(H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_name, &names),
       "cannot list group '" + abs_path + "'");
  s.close(g, "group '" + abs_path + "'");
  return names;
}

// Output index of a "NNNNNN" group name, or -1.
int output_index(const std::string& name) {
  if (name.size() != 6 || name.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::stoi(name);
}
}  // namespace

RunWriter::RunWriter(std::string path, Continue keep) : path_(std::move(path)) {
  if (keep.outputs < 1) fail_early(path_, "a continued run must keep at least its first output");
  Session s(path_, Session::Mode::open);
  for (const char* group : {"/snapshots", "/profiles"})
    for (const std::string& name : link_names(s, group))
      if (output_index(name) >= keep.outputs) s.remove_if_exists(std::string(group) + "/" + name, false);
  const hsize_t rows = keep.series_rows;
  for (const std::string& name : link_names(s, "/series")) {
    const std::string ds_path = "/series/" + name;
    const std::string what = "series '" + ds_path + "'";
    Handle dset = s.handle(H5Dopen2(s.file(), ds_path.c_str(), H5P_DEFAULT), H5Dclose, "cannot open " + what);
    Handle space = s.handle(H5Dget_space(dset.get()), H5Sclose, "cannot get dataspace of " + what);
    hsize_t n = 0;
    if (H5Sget_simple_extent_ndims(space.get()) != 1) s.fail(what + " is not one-dimensional");
    s.ok(H5Sget_simple_extent_dims(space.get(), &n, nullptr), "cannot read the length of " + what);
    if (n < rows) s.fail(what + " has " + std::to_string(n) + " rows, fewer than the " + std::to_string(rows) + " kept");
    if (n > rows) s.ok(H5Dset_extent(dset.get(), &rows), "cannot shorten " + what);
    s.close(space, "dataspace of " + what);
    s.close(dset, what);
    series_names_.push_back(name);
  }
  s.finish();
  rows_ = keep.series_rows;
}

void RunWriter::set_root_attribute(const std::string& name, const std::string& value) {
  Session s(path_, Session::Mode::open);
  s.write_string_attribute(s.file(), name, value);
  s.finish();
}

void RunWriter::set_root_attribute(const std::string& name, double value) {
  Session s(path_, Session::Mode::open);
  s.write_double_attribute(s.file(), name, value);
  s.finish();
}

void RunWriter::write_snapshot(int index, double time, const std::vector<Field>& fields,
                               const std::vector<std::pair<std::string, double>>& attributes) {
  if (index < 0 || index > 999999) fail_early(path_, "snapshot index " + std::to_string(index) + " out of range");
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const std::string& name = fields[i].name;
    if (!valid_link_name(name)) fail_early(path_, "invalid snapshot field name '" + name + "'");
    check_field(path_, "snapshot field '" + name + "'", fields[i]);
    for (std::size_t j = 0; j < i; ++j)
      if (fields[j].name == name) fail_early(path_, "duplicate snapshot field name '" + name + "'");
  }
  for (const auto& attribute : attributes)
    if (attribute.first.empty() || attribute.first == "time")
      fail_early(path_, "invalid snapshot attribute name '" + attribute.first + "'");
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "/snapshots/%06d", index);
  const std::string group_path = buffer;

  Session s(path_, Session::Mode::open);
  s.remove_if_exists(group_path, false);
  Handle lcpl = s.link_props();
  Handle group = s.handle(H5Gcreate2(s.file(), group_path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                          "cannot create group '" + group_path + "'");
  s.write_double_attribute(group.get(), "time", time);
  for (const auto& [name, value] : attributes) s.write_double_attribute(group.get(), name, value);
  for (const Field& field : fields) s.write_field(group.get(), field.name, field, lcpl.get());
  s.close(group, "group '" + group_path + "'");
  s.close(lcpl, "link property list");
  s.finish();
}

void RunWriter::append_series(const std::vector<std::pair<std::string, double>>& values) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::string& name = values[i].first;
    if (!valid_link_name(name)) fail_early(path_, "invalid series name '" + name + "'");
    for (std::size_t j = 0; j < i; ++j)
      if (values[j].first == name) fail_early(path_, "duplicate series name '" + name + "'");
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const hsize_t row = rows_;
  const hsize_t new_length = row + 1;
  auto value_of = [&](const std::string& name) -> const double* {
    for (const auto& [n, v] : values)
      if (n == name) return &v;
    return nullptr;
  };

  Session s(path_, Session::Mode::open);

  // Known series: grow to the new length (absolute, so a retried call after a failure is
  // harmless) and write this row's value, or NaN if the name is absent from this call.
  for (const std::string& name : series_names_) {
    const std::string ds_path = "/series/" + name;
    const std::string what = "series '" + ds_path + "'";
    const double* v = value_of(name);
    Handle dset = s.handle(H5Dopen2(s.file(), ds_path.c_str(), H5P_DEFAULT), H5Dclose, "cannot open " + what);
    s.ok(H5Dset_extent(dset.get(), &new_length), "cannot extend " + what);
    Handle fspace = s.handle(H5Dget_space(dset.get()), H5Sclose, "cannot get dataspace of " + what);
    const hsize_t one = 1;
    s.ok(H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, &row, nullptr, &one, nullptr),
         "cannot select row of " + what);
    Handle mspace = s.handle(H5Screate_simple(1, &one, nullptr), H5Sclose, "cannot create memory dataspace");
    s.ok(H5Dwrite(dset.get(), H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(), H5P_DEFAULT, v ? v : &nan),
         "cannot write " + what);
    s.close(mspace, "memory dataspace");
    s.close(fspace, "dataspace of " + what);
    s.close(dset, what);
  }

  // New series: create at the new length, NaN for the rows before this one.
  Handle lcpl;
  for (const auto& [name, value] : values) {
    if (std::find(series_names_.begin(), series_names_.end(), name) != series_names_.end()) continue;
    if (lcpl.get() < 0) lcpl = s.link_props();
    const std::string ds_path = "/series/" + name;
    const std::string what = "series '" + ds_path + "'";
    const hsize_t max_dims = H5S_UNLIMITED;
    Handle space = s.handle(H5Screate_simple(1, &new_length, &max_dims), H5Sclose, "cannot create dataspace for " + what);
    Handle dcpl = s.handle(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "cannot create dataset property list");
    s.ok(H5Pset_chunk(dcpl.get(), 1, &kSeriesChunk), "cannot set chunking for " + what);
    s.ok(H5Pset_fill_value(dcpl.get(), H5T_NATIVE_DOUBLE, &nan), "cannot set fill value for " + what);
    Handle dset = s.handle(
        H5Dcreate2(s.file(), ds_path.c_str(), H5T_IEEE_F64LE, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT),
        H5Dclose, "cannot create " + what);
    series_names_.push_back(name);  // exists in the file from now on, even if a later step fails
    std::vector<double> column(static_cast<std::size_t>(new_length), nan);
    column.back() = value;
    s.ok(H5Dwrite(dset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, column.data()), "cannot write " + what);
    s.close(dset, what);
    s.close(dcpl, "dataset property list");
    s.close(space, "dataspace of " + what);
  }
  s.close(lcpl, "link property list");
  s.finish();
  rows_ = static_cast<std::size_t>(new_length);
}

void RunWriter::write_dataset(const std::string& path, const Field& field) {
  // Absolute path: "/" followed by one or more valid link names separated by single '/'.
  bool valid = path.size() > 1 && path.front() == '/';
  for (std::size_t begin = 1; valid && begin <= path.size();) {
    std::size_t end = path.find('/', begin);
    if (end == std::string::npos) end = path.size();
    valid = valid_link_name(std::string_view(path).substr(begin, end - begin));
    begin = end + 1;
  }
  if (!valid) fail_early(path_, "invalid dataset path '" + path + "' (must be absolute, e.g. /group/name)");
  check_field(path_, "dataset '" + path + "'", field);

  Session s(path_, Session::Mode::open);
  s.remove_if_exists(path, true);
  Handle lcpl = s.link_props();
  s.write_field(s.file(), path, field, lcpl.get());
  s.close(lcpl, "link property list");
  s.finish();
}

}  // namespace fvpm
