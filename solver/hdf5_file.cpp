// The HDF5 layer (see hdf5_file.hpp).
#include "solver/hdf5_file.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <mutex>
#include <thread>

namespace fvpm {

namespace {

constexpr hsize_t kSeriesChunk = 256;
// A reader's file lock is waited for kLockAttempts x kLockWait before writing without the lock.
constexpr int kLockAttempts = 30;
constexpr std::chrono::milliseconds kLockWait{100};

// Once per process, before the first other HDF5 call: no clean-up of HDF5 at exit (after a write
// that failed, e.g. on a full disk, HDF5 1.10 cannot close that file, and its exit handler then
// crashes in H5F__close_cb; every file fvpm opens is closed, or dropped, by its Handle anyway),
// and no automatic printing of HDF5's error stack (errors are reported through Hdf5Error).
void silence_hdf5_errors() {
  static std::once_flag once;
  std::call_once(once, [] {
    H5dont_atexit();  // fails harmlessly if the library is already initialised (e.g. by h5py)
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  });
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

[[noreturn]] void fail_file(const std::string& path, const std::string& what) {
  const std::string detail = hdf5_error_detail();
  throw Hdf5Error(path + ": " + what + (detail.empty() ? "" : " (HDF5: " + detail + ")"));
}

herr_t collect_link(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

herr_t collect_attribute_name(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

}  // namespace

// ---- Hdf5Handle ----

Hdf5Handle::Hdf5Handle(Hdf5Handle&& other) noexcept : id_(other.id_), closer_(other.closer_) {
  other.id_ = H5I_INVALID_HID;
}

Hdf5Handle& Hdf5Handle::operator=(Hdf5Handle&& other) noexcept {
  if (this != &other) {
    release();
    id_ = other.id_;
    closer_ = other.closer_;
    other.id_ = H5I_INVALID_HID;
  }
  return *this;
}

herr_t Hdf5Handle::close() {
  herr_t status = 0;
  if (id_ >= 0) status = closer_(id_);
  id_ = H5I_INVALID_HID;
  return status;
}

void Hdf5Handle::release() noexcept {
  if (id_ >= 0) closer_(id_);
  id_ = H5I_INVALID_HID;
}

// ---- opening and closing ----

Hdf5File::Hdf5File(std::string path, Hdf5Handle file, bool writable)
    : path_(std::move(path)), file_(std::move(file)), writable_(writable) {}

Hdf5File Hdf5File::create(const std::string& file, const std::string& shown_as) {
  silence_hdf5_errors();
  const std::string& path = shown_as.empty() ? file : shown_as;
  const hid_t id = H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (id < 0) fail_file(path, "cannot create file");
  return Hdf5File(path, Hdf5Handle(id, H5Fclose), true);
}

Hdf5File Hdf5File::open(const std::string& file, Access access, const std::string& shown_as) {
  silence_hdf5_errors();
  const std::string& path = shown_as.empty() ? file : shown_as;
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw Hdf5Error(path + ": no such file");
  const htri_t hdf5 = H5Fis_hdf5(file.c_str());
  if (hdf5 == 0) throw Hdf5Error(path + ": not an HDF5 file");
  const char* damaged = "cannot open the file (damaged or truncated?)";
  if (hdf5 < 0) fail_file(path, damaged);
  if (access == Access::read) {
    const hid_t id = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (id < 0) fail_file(path, damaged);
    return Hdf5File(path, Hdf5Handle(id, H5Fclose), false);
  }
  hid_t id = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  for (int attempt = 1; attempt < kLockAttempts && id < 0; ++attempt) {
    std::this_thread::sleep_for(kLockWait);
    id = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  }
  if (id < 0) {
    Hdf5Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    if (!fapl.valid()) fail_file(path, "cannot create a file access property list");
    if (H5Pset_file_locking(fapl.get(), false, true) < 0) fail_file(path, "cannot disable file locking");
    id = H5Fopen(file.c_str(), H5F_ACC_RDWR, fapl.get());
    if (id < 0) fail_file(path, "cannot open file for writing");
    static std::once_flag warned;
    std::call_once(warned, [&] {
      std::fprintf(stderr, "\nfvpm: warning: %s is held open by another process; writing without the HDF5 file lock\n",
                   path.c_str());
    });
  }
  return Hdf5File(path, Hdf5Handle(id, H5Fclose), true);
}

void Hdf5File::close() {
  if (!file_.valid()) return;
  if (writable_ && H5Fflush(file_.get(), H5F_SCOPE_LOCAL) < 0) fail("/", "cannot flush file");
  if (file_.close() < 0) fail_file(path_, "cannot close file");
}

// ---- checks ----

void Hdf5File::fail(const std::string& object, const std::string& what) const {
  fail_file(path_, "'" + object + "': " + what);
}

Hdf5Handle Hdf5File::check(hid_t id, Hdf5Handle::Closer closer, const std::string& object,
                           const std::string& what) const {
  if (id < 0) fail(object, what);
  return Hdf5Handle(id, closer);
}

void Hdf5File::check(herr_t status, const std::string& object, const std::string& what) const {
  if (status < 0) fail(object, what);
}

bool Hdf5File::check_tri(htri_t result, const std::string& object, const std::string& what) const {
  if (result < 0) fail(object, what);
  return result > 0;
}

void Hdf5File::close_checked(Hdf5Handle& h, const std::string& object, const std::string& what) const {
  check(h.close(), object, "cannot close " + what);
}

// ---- objects ----

Hdf5Handle Hdf5File::link_properties(const std::string& object) const {
  Hdf5Handle lcpl = check(H5Pcreate(H5P_LINK_CREATE), H5Pclose, object, "cannot create a link property list");
  check(H5Pset_create_intermediate_group(lcpl.get(), 1), object, "cannot set intermediate group creation");
  check(H5Pset_char_encoding(lcpl.get(), H5T_CSET_UTF8), object, "cannot set the link name encoding");
  return lcpl;
}

Hdf5Handle Hdf5File::open_object(const std::string& object) const {
  return check(H5Oopen(file_.get(), object.c_str(), H5P_DEFAULT), H5Oclose, object, "cannot open");
}

Hdf5Handle Hdf5File::open_dataset(const std::string& dataset) const {
  return check(H5Dopen2(file_.get(), dataset.c_str(), H5P_DEFAULT), H5Dclose, dataset, "cannot open dataset");
}

bool Hdf5File::exists(const std::string& object) const {
  if (object == "/") return true;
  for (std::size_t pos = object.find('/', 1);; pos = object.find('/', pos + 1)) {
    const std::string prefix = object.substr(0, pos);
    if (!check_tri(H5Lexists(file_.get(), prefix.c_str(), H5P_DEFAULT), prefix, "cannot check whether it exists"))
      return false;
    if (pos == std::string::npos) return true;
  }
}

bool Hdf5File::is_dataset(const std::string& object) const {
  if (!exists(object)) return false;
  Hdf5Handle obj = open_object(object);
  const H5I_type_t type = H5Iget_type(obj.get());
  if (type == H5I_BADID) fail(object, "cannot get the object type");
  return type == H5I_DATASET;
}

std::vector<std::string> Hdf5File::links(const std::string& group) const {
  std::vector<std::string> names;
  if (!exists(group)) return names;
  Hdf5Handle g = check(H5Gopen2(file_.get(), group.c_str(), H5P_DEFAULT), H5Gclose, group, "cannot open group");
  hsize_t idx = 0;
  check(H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_link, &names), group, "cannot list group");
  close_checked(g, group, "group");
  return names;
}

void Hdf5File::create_group(const std::string& group) {
  Hdf5Handle lcpl = link_properties(group);
  Hdf5Handle g = check(H5Gcreate2(file_.get(), group.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose, group,
                       "cannot create group");
  close_checked(g, group, "group");
  close_checked(lcpl, group, "link property list");
}

void Hdf5File::remove(const std::string& object) {
  if (exists(object)) check(H5Ldelete(file_.get(), object.c_str(), H5P_DEFAULT), object, "cannot delete");
}

// ---- attributes ----

void Hdf5File::write_attribute(const std::string& object, const std::string& name, hid_t file_type, hid_t mem_type,
                               const void* value) {
  const std::string what = "attribute '" + name + "'";
  Hdf5Handle obj = open_object(object);
  if (check_tri(H5Aexists(obj.get(), name.c_str()), object, "cannot check whether " + what + " exists"))
    check(H5Adelete(obj.get(), name.c_str()), object, "cannot delete the existing " + what);
  Hdf5Handle space = check(H5Screate(H5S_SCALAR), H5Sclose, object, "cannot create the dataspace of " + what);
  Hdf5Handle attr = check(H5Acreate2(obj.get(), name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                          H5Aclose, object, "cannot create " + what);
  check(H5Awrite(attr.get(), mem_type, value), object, "cannot write " + what);
  close_checked(attr, object, what);
  close_checked(space, object, "dataspace of " + what);
  close_checked(obj, object, "object");
}

void Hdf5File::set_attribute(const std::string& object, const std::string& name, double value) {
  write_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

void Hdf5File::set_attribute(const std::string& object, const std::string& name, const std::string& value) {
  // Variable-length UTF-8 string: h5py returns it as str, and long text (the case file) lives on
  // the global heap rather than in the object header.
  Hdf5Handle type = check(H5Tcopy(H5T_C_S1), H5Tclose, object, "cannot create a string type");
  check(H5Tset_size(type.get(), H5T_VARIABLE), object, "cannot set the string type size");
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), object, "cannot set the string type encoding");
  const char* text = value.c_str();
  write_attribute(object, name, type.get(), type.get(), &text);
  close_checked(type, object, "string type");
}

Hdf5Attributes Hdf5File::attributes(const std::string& object) const {
  Hdf5Attributes out;
  Hdf5Handle obj = open_object(object);
  std::vector<std::string> names;
  hsize_t idx = 0;
  check(H5Aiterate2(obj.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_attribute_name, &names), object,
        "cannot list the attributes");
  for (const std::string& name : names) {
    const std::string what = "attribute '" + name + "'";
    Hdf5Handle attr = check(H5Aopen(obj.get(), name.c_str(), H5P_DEFAULT), H5Aclose, object, "cannot open " + what);
    Hdf5Handle type = check(H5Aget_type(attr.get()), H5Tclose, object, "cannot get the type of " + what);
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls == H5T_FLOAT || cls == H5T_INTEGER) {
      double v = 0.0;
      check(H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &v), object, "cannot read " + what);
      out.numbers[name] = v;
    } else if (cls == H5T_STRING) {
      const bool variable = check_tri(H5Tis_variable_str(type.get()), object, "cannot inspect " + what);
      Hdf5Handle mem = check(H5Tcopy(H5T_C_S1), H5Tclose, object, "cannot create a string type");
      check(H5Tset_cset(mem.get(), H5Tget_cset(type.get())), object, "cannot set the string encoding");
      if (variable) {
        check(H5Tset_size(mem.get(), H5T_VARIABLE), object, "cannot set the string type size");
        char* text = nullptr;
        check(H5Aread(attr.get(), mem.get(), &text), object, "cannot read " + what);
        out.texts[name] = text != nullptr ? text : "";
        H5free_memory(text);
      } else {
        const std::size_t n = H5Tget_size(type.get());
        if (n == 0) fail(object, "cannot get the size of " + what);
        check(H5Tset_size(mem.get(), n), object, "cannot set the string type size");
        std::string text(n, '\0');
        check(H5Aread(attr.get(), mem.get(), text.data()), object, "cannot read " + what);
        out.texts[name] = text.substr(0, text.find('\0'));
      }
    }
  }
  return out;
}

// ---- datasets ----

void Hdf5File::write_data(const std::string& dataset, hid_t file_type, hid_t mem_type, const void* data, int rank,
                          const hsize_t* dims) {
  Hdf5Handle lcpl = link_properties(dataset);
  Hdf5Handle space = check(H5Screate_simple(rank, dims, nullptr), H5Sclose, dataset, "cannot create the dataspace");
  Hdf5Handle dset = check(H5Dcreate2(file_.get(), dataset.c_str(), file_type, space.get(), lcpl.get(), H5P_DEFAULT,
                                     H5P_DEFAULT),
                          H5Dclose, dataset, "cannot create dataset");
  hsize_t n = 1;
  for (int k = 0; k < rank; ++k) n *= dims[k];
  if (n > 0) check(H5Dwrite(dset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), dataset, "cannot write");
  close_checked(dset, dataset, "dataset");
  close_checked(space, dataset, "dataspace");
  close_checked(lcpl, dataset, "link property list");
}

void Hdf5File::write(const std::string& dataset, const double* data, std::size_t rows, std::size_t cols) {
  const hsize_t dims[2] = {static_cast<hsize_t>(rows), static_cast<hsize_t>(cols)};
  write_data(dataset, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, data, cols == 1 ? 1 : 2, dims);
}

void Hdf5File::write(const std::string& dataset, const std::int64_t* data, std::size_t rows) {
  const hsize_t dims[1] = {static_cast<hsize_t>(rows)};
  write_data(dataset, H5T_STD_I64LE, H5T_NATIVE_INT64, data, 1, dims);
}

void Hdf5File::write(const std::string& dataset, const std::int64_t* data, std::size_t rows, std::size_t cols) {
  const hsize_t dims[2] = {static_cast<hsize_t>(rows), static_cast<hsize_t>(cols)};
  write_data(dataset, H5T_STD_I64LE, H5T_NATIVE_INT64, data, 2, dims);
}

void Hdf5File::write(const std::string& dataset, const std::int32_t* data, std::size_t rows) {
  const hsize_t dims[1] = {static_cast<hsize_t>(rows)};
  write_data(dataset, H5T_STD_I32LE, H5T_NATIVE_INT32, data, 1, dims);
}

Hdf5Shape Hdf5File::shape(const std::string& dataset) const {
  Hdf5Handle dset = open_dataset(dataset);
  Hdf5Handle space = check(H5Dget_space(dset.get()), H5Sclose, dataset, "cannot get the dataspace");
  Hdf5Handle type = check(H5Dget_type(dset.get()), H5Tclose, dataset, "cannot get the type");
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) fail(dataset, "is not a numeric dataset");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank != 1 && rank != 2) fail(dataset, "has rank " + std::to_string(rank) + ", expected 1 or 2");
  hsize_t dims[2] = {0, 1};
  check(H5Sget_simple_extent_dims(space.get(), dims, nullptr), dataset, "cannot read the shape");
  Hdf5Shape s;
  s.rank = rank;
  s.rows = dims[0];
  s.cols = rank == 2 ? dims[1] : 1;
  s.integer = cls == H5T_INTEGER;
  s.bytes = H5Tget_size(type.get());
  close_checked(type, dataset, "datatype");
  close_checked(space, dataset, "dataspace");
  close_checked(dset, dataset, "dataset");
  return s;
}

Hdf5Array Hdf5File::read(const std::string& dataset) const {
  const Hdf5Shape s = shape(dataset);  // a numeric dataset of rank 1 or 2, else fails naming it
  Hdf5Array a;
  a.rank = s.rank;
  a.rows = s.rows;
  a.cols = s.cols;
  a.integer = s.integer;
  a.real.resize(a.rows * a.cols);
  if (a.real.empty()) return a;
  Hdf5Handle dset = open_dataset(dataset);
  check(H5Dread(dset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.real.data()), dataset, "cannot read");
  if (a.integer) {
    a.integers.resize(a.real.size());
    check(H5Dread(dset.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.integers.data()), dataset,
          "cannot read");
  }
  return a;
}

// ---- series ----

void Hdf5File::create_series(const std::string& dataset, const std::vector<double>& column) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const hsize_t length = column.size(), max_length = H5S_UNLIMITED;
  Hdf5Handle lcpl = link_properties(dataset);
  Hdf5Handle space = check(H5Screate_simple(1, &length, &max_length), H5Sclose, dataset, "cannot create the dataspace");
  Hdf5Handle dcpl = check(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, dataset, "cannot create a dataset property list");
  check(H5Pset_chunk(dcpl.get(), 1, &kSeriesChunk), dataset, "cannot set the chunking");
  check(H5Pset_fill_value(dcpl.get(), H5T_NATIVE_DOUBLE, &nan), dataset, "cannot set the fill value");
  Hdf5Handle dset = check(H5Dcreate2(file_.get(), dataset.c_str(), H5T_IEEE_F64LE, space.get(), lcpl.get(), dcpl.get(),
                                     H5P_DEFAULT),
                          H5Dclose, dataset, "cannot create dataset");
  if (length > 0)
    check(H5Dwrite(dset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, column.data()), dataset,
          "cannot write");
  close_checked(dset, dataset, "dataset");
  close_checked(dcpl, dataset, "dataset property list");
  close_checked(space, dataset, "dataspace");
  close_checked(lcpl, dataset, "link property list");
}

std::size_t Hdf5File::series_length(const std::string& dataset) const {
  Hdf5Handle dset = open_dataset(dataset);
  Hdf5Handle space = check(H5Dget_space(dset.get()), H5Sclose, dataset, "cannot get the dataspace");
  if (H5Sget_simple_extent_ndims(space.get()) != 1) fail(dataset, "is not one-dimensional");
  hsize_t n = 0;
  check(H5Sget_simple_extent_dims(space.get(), &n, nullptr), dataset, "cannot read the length");
  return static_cast<std::size_t>(n);
}

void Hdf5File::write_series_rows(const std::string& dataset, std::size_t length, std::size_t first,
                                 const double* values, std::size_t count) {
  if (count == 0 || first + count > length)
    fail(dataset, "rows " + std::to_string(first) + " + " + std::to_string(count) + " beyond the length " +
                      std::to_string(length));
  Hdf5Handle dset = open_dataset(dataset);
  const hsize_t n = length, r = first, k = count;
  check(H5Dset_extent(dset.get(), &n), dataset, "cannot extend");
  Hdf5Handle fspace = check(H5Dget_space(dset.get()), H5Sclose, dataset, "cannot get the dataspace");
  check(H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, &r, nullptr, &k, nullptr), dataset,
        "cannot select rows " + std::to_string(first) + " + " + std::to_string(count));
  Hdf5Handle mspace = check(H5Screate_simple(1, &k, nullptr), H5Sclose, dataset, "cannot create a memory dataspace");
  check(H5Dwrite(dset.get(), H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(), H5P_DEFAULT, values), dataset,
        "cannot write rows " + std::to_string(first) + " + " + std::to_string(count));
  close_checked(mspace, dataset, "memory dataspace");
  close_checked(fspace, dataset, "dataspace");
  close_checked(dset, dataset, "dataset");
}

void Hdf5File::truncate_series(const std::string& dataset, std::size_t length) {
  Hdf5Handle dset = open_dataset(dataset);
  const hsize_t n = length;
  check(H5Dset_extent(dset.get(), &n), dataset, "cannot shorten");
  close_checked(dset, dataset, "dataset");
}

}  // namespace fvpm
