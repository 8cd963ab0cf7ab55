// The one HDF5 layer of fvpm (HDF5 C API): the run-file writer (solver/hdf5_writer.hpp), the
// reader of `fvpm resume` and `fvpm study` (app/run_file.hpp) and the Python module's readers go
// through it. Every HDF5 identifier is owned by a Handle (closed when it goes out of scope, so an
// exception closes whatever is open); on the normal path every close is checked. Every HDF5 call
// is checked: a failure throws Hdf5Error naming the file, the object and what failed, with the
// innermost message of HDF5's error stack (HDF5's own printing of the stack is switched off).
// Objects are named by absolute paths ("/snapshots/000003/position"; "/" is the root group).
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace fvpm {

class Hdf5Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Owning wrapper for one HDF5 identifier.
class Hdf5Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Hdf5Handle() = default;
  Hdf5Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Hdf5Handle(const Hdf5Handle&) = delete;
  Hdf5Handle& operator=(const Hdf5Handle&) = delete;
  Hdf5Handle(Hdf5Handle&& other) noexcept;
  Hdf5Handle& operator=(Hdf5Handle&& other) noexcept;
  ~Hdf5Handle() { release(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  herr_t close();  // closes now; the closer's result (0 if nothing was open)

 private:
  void release() noexcept;  // error path: the result is deliberately ignored
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// A dataset read back: shape (rows) or (rows, cols); doubles, or 64-bit integers for an integer dataset.
struct Hdf5Array {
  int rank = 1;
  std::size_t rows = 0, cols = 1;
  bool integer = false;
  std::vector<double> real;           // row-major (integer datasets too, converted)
  std::vector<std::int64_t> integers;  // integer datasets only
};

// What a dataset holds, without its data: rank 1 (rows) or 2 (rows, cols); element class and size.
struct Hdf5Shape {
  int rank = 1;
  std::size_t rows = 0, cols = 1;
  bool integer = false;
  std::size_t bytes = 8;  // size of one element
};

// Root or group attributes read back: numeric (float or integer) and string ones.
struct Hdf5Attributes {
  std::map<std::string, double> numbers;
  std::map<std::string, std::string> texts;
};

class Hdf5File {
 public:
  enum class Access { read, write };
  // Creates (truncates) the file. shown_as: the name its messages give it instead of `path` (the
  // run file that a side copy will replace, solver/side_file.hpp).
  static Hdf5File create(const std::string& path, const std::string& shown_as = "");
  // Opens an existing file. A missing file, a file that is not HDF5, and a damaged one (e.g.
  // truncated) each get their own message. For writing, a reader holding HDF5's file lock (h5py,
  // a plotting script) is waited for up to ~3 s, then the file is opened without the lock (with a
  // warning once per process; the reader may see a changing file, the run is unaffected).
  static Hdf5File open(const std::string& path, Access access, const std::string& shown_as = "");

  Hdf5File(Hdf5File&&) noexcept = default;
  Hdf5File& operator=(Hdf5File&&) noexcept = default;

  // Flushes (when writable) and closes, checked. Without it the destructor closes unchecked.
  void close();
  const std::string& path() const { return path_; }  // as shown in messages

  // Does the object exist? Missing intermediate groups give false, not an error.
  bool exists(const std::string& object) const;
  bool is_dataset(const std::string& object) const;
  // Names of the links in a group, in name order (empty if the group does not exist).
  std::vector<std::string> links(const std::string& group) const;
  void create_group(const std::string& group);  // and missing intermediate groups
  void remove(const std::string& object);        // if present

  // Creates or replaces a scalar attribute on an object (a group or the root "/").
  void set_attribute(const std::string& object, const std::string& name, double value);
  void set_attribute(const std::string& object, const std::string& name, const std::string& value);
  // Every numeric and string attribute of the object (others are skipped).
  Hdf5Attributes attributes(const std::string& object) const;

  // Creates a dataset (missing intermediate groups too): doubles of shape (rows) if cols == 1,
  // else (rows, cols), row-major; or 64-bit integers of shape (rows).
  void write(const std::string& dataset, const double* data, std::size_t rows, std::size_t cols);
  void write(const std::string& dataset, const std::int64_t* data, std::size_t rows);
  // 64-bit integers of shape (rows, cols) (e.g. the wall segments' point indices); 32-bit integers of shape (rows).
  void write(const std::string& dataset, const std::int64_t* data, std::size_t rows, std::size_t cols);
  void write(const std::string& dataset, const std::int32_t* data, std::size_t rows);
  // A dataset of rank 1 or 2 (floating point or integer).
  Hdf5Array read(const std::string& dataset) const;
  // The shape and element type of a dataset of rank 1 or 2, without reading its data.
  Hdf5Shape shape(const std::string& dataset) const;

  // Extendible 1-D series (/series/): created chunked with NaN fill from a whole column; the length
  // of one; one element written at `row`, the series extended to `length` first.
  void create_series(const std::string& dataset, const std::vector<double>& column);
  std::size_t series_length(const std::string& dataset) const;
  void write_series_element(const std::string& dataset, std::size_t length, std::size_t row, double value) {
    write_series_rows(dataset, length, row, &value, 1);
  }
  // `count` elements at rows first .. first + count - 1, the series extended to `length` first.
  void write_series_rows(const std::string& dataset, std::size_t length, std::size_t first, const double* values,
                         std::size_t count);
  void truncate_series(const std::string& dataset, std::size_t length);

  // Throws Hdf5Error "<file>: '<object>': <what> (HDF5: <innermost error>)".
  [[noreturn]] void fail(const std::string& object, const std::string& what) const;

 private:
  Hdf5File(std::string path, Hdf5Handle file, bool writable);
  Hdf5Handle check(hid_t id, Hdf5Handle::Closer closer, const std::string& object, const std::string& what) const;
  void check(herr_t status, const std::string& object, const std::string& what) const;
  bool check_tri(htri_t result, const std::string& object, const std::string& what) const;
  void close_checked(Hdf5Handle& h, const std::string& object, const std::string& what) const;
  Hdf5Handle link_properties(const std::string& object) const;
  Hdf5Handle open_object(const std::string& object) const;
  Hdf5Handle open_dataset(const std::string& dataset) const;
  void write_attribute(const std::string& object, const std::string& name, hid_t file_type, hid_t mem_type,
                       const void* value);
  void write_data(const std::string& dataset, hid_t file_type, hid_t mem_type, const void* data, int rank,
                  const hsize_t* dims);

  std::string path_;
  Hdf5Handle file_;
  bool writable_ = false;
};

}  // namespace fvpm
