// Unit tests for fvpm::RunWriter. Files are read back with the HDF5 C API directly.
#include "solver/hdf5_writer.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/mount.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using fvpm::Field;
using fvpm::RunWriter;

namespace {

// ---- Read-back helpers (throw std::runtime_error on any HDF5 failure) ----

void require(bool ok, const std::string& what) {
  if (!ok) throw std::runtime_error("read-back failed: " + what);
}

// Minimal owning wrapper for read-back identifiers.
struct Id {
  hid_t id;
  herr_t (*closer)(hid_t);
  Id(hid_t i, herr_t (*c)(hid_t), const std::string& what) : id(i), closer(c) { require(i >= 0, what); }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  ~Id() { closer(id); }
  operator hid_t() const { return id; }
};

Id open_file(const fs::path& p) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  return Id(H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "open " + p.string());
}

// True if every component of the absolute path exists.
bool path_exists(hid_t file, const std::string& path) {
  std::size_t pos = 0;
  while (pos != std::string::npos) {
    pos = path.find('/', pos + 1);
    const htri_t r = H5Lexists(file, path.substr(0, pos).c_str(), H5P_DEFAULT);
    require(r >= 0, "H5Lexists " + path);
    if (r == 0) return false;
  }
  return true;
}

bool is_group(hid_t file, const std::string& path) {
  Id obj(H5Oopen(file, path.c_str(), H5P_DEFAULT), H5Oclose, "open object " + path);
  return H5Iget_type(obj) == H5I_GROUP;
}

struct StringAttr {
  std::string value;
  bool variable_length = false;
  bool utf8 = false;
};

StringAttr read_string_attr(hid_t file, const std::string& obj, const std::string& name) {
  Id attr(H5Aopen_by_name(file, obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, "open attr " + name);
  Id ftype(H5Aget_type(attr), H5Tclose, "attr type " + name);
  require(H5Tget_class(ftype) == H5T_STRING, "attribute " + name + " is not a string");
  StringAttr out;
  out.utf8 = H5Tget_cset(ftype) == H5T_CSET_UTF8;
  const htri_t vl = H5Tis_variable_str(ftype);
  require(vl >= 0, "H5Tis_variable_str");
  out.variable_length = vl > 0;
  Id mtype(H5Tcopy(H5T_C_S1), H5Tclose, "copy string type");
  if (out.variable_length) {
    require(H5Tset_size(mtype, H5T_VARIABLE) >= 0, "set size");
    require(H5Tset_cset(mtype, H5Tget_cset(ftype)) >= 0, "set cset");
    char* text = nullptr;
    require(H5Aread(attr, mtype, &text) >= 0, "read attr " + name);
    out.value = text ? text : "";
    H5free_memory(text);
  } else {
    const std::size_t size = H5Tget_size(ftype);
    require(H5Tset_size(mtype, size) >= 0, "set size");
    std::string buffer(size, '\0');
    require(H5Aread(attr, mtype, buffer.data()) >= 0, "read attr " + name);
    out.value = buffer.substr(0, buffer.find('\0'));
  }
  return out;
}

double read_double_attr(hid_t file, const std::string& obj, const std::string& name) {
  Id attr(H5Aopen_by_name(file, obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, "open attr " + name);
  Id ftype(H5Aget_type(attr), H5Tclose, "attr type " + name);
  require(H5Tget_class(ftype) == H5T_FLOAT, "attribute " + name + " is not a float");
  double value = 0.0;
  require(H5Aread(attr, H5T_NATIVE_DOUBLE, &value) >= 0, "read attr " + name);
  return value;
}

struct Data {
  std::vector<hsize_t> dims;
  std::vector<hsize_t> max_dims;
  std::vector<double> values;
  bool chunked = false;
};

Data read_dataset(hid_t file, const std::string& path) {
  Id dset(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose, "open dataset " + path);
  Id space(H5Dget_space(dset), H5Sclose, "dataspace " + path);
  const int rank = H5Sget_simple_extent_ndims(space);
  require(rank >= 0, "rank " + path);
  Data out;
  out.dims.resize(static_cast<std::size_t>(rank));
  out.max_dims.resize(static_cast<std::size_t>(rank));
  require(H5Sget_simple_extent_dims(space, out.dims.data(), out.max_dims.data()) >= 0, "dims " + path);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  require(n >= 0, "npoints " + path);
  out.values.resize(static_cast<std::size_t>(n));
  if (n > 0) require(H5Dread(dset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.values.data()) >= 0, "read");
  Id dcpl(H5Dget_create_plist(dset), H5Pclose, "dcpl " + path);
  out.chunked = H5Pget_layout(dcpl) == H5D_CHUNKED;
  return out;
}

// Element-wise equality in which NaN equals NaN.
void expect_values(const std::vector<double>& actual, const std::vector<double>& expected, const std::string& label) {
  ASSERT_EQ(actual.size(), expected.size()) << label;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (std::isnan(expected[i]))
      EXPECT_TRUE(std::isnan(actual[i])) << label << "[" << i << "] = " << actual[i];
    else
      EXPECT_EQ(actual[i], expected[i]) << label << "[" << i << "]";
  }
}

const double kNaN = std::nan("");

// ---- Fixture: one fresh temporary directory per test ----

class Hdf5WriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("fvpm_test_hdf5_writer_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path file(const std::string& name = "run.h5") const { return dir_ / name; }

  fs::path dir_;
};

TEST_F(Hdf5WriterTest, ConstructorWritesRootAttributesAndGroups) {
  const std::string toml = "[case]\ntype = \"taylor_green\"\n# Δt in seconds\ndt = 1e-3\n";
  RunWriter w(file().string(), {{"schema_version", "1"}, {"case_type", "taylor_green"}, {"case_file", toml}});
  EXPECT_EQ(w.path(), file().string());
  EXPECT_EQ(w.series_length(), 0u);

  auto f = open_file(file());
  for (const auto& [name, value] :
       std::vector<std::pair<std::string, std::string>>{{"schema_version", "1"}, {"case_type", "taylor_green"}, {"case_file", toml}}) {
    const StringAttr a = read_string_attr(f, "/", name);
    EXPECT_EQ(a.value, value) << name;
    EXPECT_TRUE(a.utf8) << name;  // h5py decodes UTF-8 strings to str
  }
  ASSERT_TRUE(path_exists(f, "/snapshots"));
  ASSERT_TRUE(path_exists(f, "/series"));
  EXPECT_TRUE(is_group(f, "/snapshots"));
  EXPECT_TRUE(is_group(f, "/series"));
}

TEST_F(Hdf5WriterTest, ConstructorTruncatesExistingFile) {
  {
    RunWriter w(file().string(), {{"status", "old"}});
    w.set_root_attribute("stale", 1.0);
  }
  RunWriter w(file().string(), {{"status", "new"}});
  auto f = open_file(file());
  EXPECT_EQ(read_string_attr(f, "/", "status").value, "new");
  EXPECT_EQ(H5Aexists(f, "stale"), 0);
}

TEST_F(Hdf5WriterTest, SetRootAttributeCreatesAndReplaces) {
  RunWriter w(file().string(), {{"status", "running"}});
  w.set_root_attribute("status", std::string("finished"));
  w.set_root_attribute("wall_time", 12.5);
  w.set_root_attribute("wall_time", 13.25);
  w.set_root_attribute("note", std::string("first"));
  w.set_root_attribute("note", 2.0);  // replacing may change the type
  w.set_root_attribute("empty", std::string());

  auto f = open_file(file());
  EXPECT_EQ(read_string_attr(f, "/", "status").value, "finished");
  EXPECT_EQ(read_double_attr(f, "/", "wall_time"), 13.25);
  EXPECT_EQ(read_double_attr(f, "/", "note"), 2.0);
  EXPECT_EQ(read_string_attr(f, "/", "empty").value, "");
}

TEST_F(Hdf5WriterTest, SnapshotDatasetsShapesAndTime) {
  RunWriter w(file().string(), {});
  const std::vector<double> h = {0.1, 0.2, 0.3};
  const std::vector<double> x = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0};  // 3 x 2 row-major
  w.write_snapshot(7, 0.125, {{"h", h.data(), 3, 1}, {"x", x.data(), 3, 2}, {"empty", nullptr, 0, 1},
                              {"empty2", nullptr, 0, 2}});

  auto f = open_file(file());
  ASSERT_TRUE(path_exists(f, "/snapshots/000007"));
  EXPECT_TRUE(is_group(f, "/snapshots/000007"));
  EXPECT_EQ(read_double_attr(f, "/snapshots/000007", "time"), 0.125);

  const Data dh = read_dataset(f, "/snapshots/000007/h");
  EXPECT_EQ(dh.dims, (std::vector<hsize_t>{3}));
  expect_values(dh.values, h, "h");

  const Data dx = read_dataset(f, "/snapshots/000007/x");
  EXPECT_EQ(dx.dims, (std::vector<hsize_t>{3, 2}));
  expect_values(dx.values, x, "x");

  const Data de = read_dataset(f, "/snapshots/000007/empty");
  EXPECT_EQ(de.dims, (std::vector<hsize_t>{0}));
  EXPECT_TRUE(de.values.empty());
  EXPECT_EQ(read_dataset(f, "/snapshots/000007/empty2").dims, (std::vector<hsize_t>{0, 2}));
}

TEST_F(Hdf5WriterTest, SnapshotNamesAreSixDigitZeroPadded) {
  RunWriter w(file().string(), {});
  const double v = 1.0;
  w.write_snapshot(0, 0.0, {{"u", &v, 1, 1}});
  w.write_snapshot(123456, 1.0, {{"u", &v, 1, 1}});
  auto f = open_file(file());
  EXPECT_TRUE(path_exists(f, "/snapshots/000000/u"));
  EXPECT_TRUE(path_exists(f, "/snapshots/123456/u"));
}

TEST_F(Hdf5WriterTest, SnapshotIsReplaced) {
  RunWriter w(file().string(), {});
  const std::vector<double> a = {1, 2, 3}, b = {4, 5}, c = {9, 8, 7, 6};
  w.write_snapshot(3, 1.0, {{"a", a.data(), 3, 1}, {"b", b.data(), 2, 1}});
  w.write_snapshot(4, 2.0, {{"a", a.data(), 3, 1}});
  w.write_snapshot(3, 1.5, {{"a", c.data(), 2, 2}});

  auto f = open_file(file());
  EXPECT_EQ(read_double_attr(f, "/snapshots/000003", "time"), 1.5);
  EXPECT_FALSE(path_exists(f, "/snapshots/000003/b"));
  const Data da = read_dataset(f, "/snapshots/000003/a");
  EXPECT_EQ(da.dims, (std::vector<hsize_t>{2, 2}));
  expect_values(da.values, c, "a");
  // Other snapshots are untouched.
  EXPECT_EQ(read_double_attr(f, "/snapshots/000004", "time"), 2.0);
  expect_values(read_dataset(f, "/snapshots/000004/a").values, a, "000004/a");
}

TEST_F(Hdf5WriterTest, SnapshotRejectsBadInput) {
  RunWriter w(file().string(), {});
  const double v = 1.0;
  EXPECT_THROW(w.write_snapshot(-1, 0.0, {}), std::runtime_error);
  EXPECT_THROW(w.write_snapshot(0, 0.0, {{"a/b", &v, 1, 1}}), std::runtime_error);
  EXPECT_THROW(w.write_snapshot(0, 0.0, {{"", &v, 1, 1}}), std::runtime_error);
  EXPECT_THROW(w.write_snapshot(0, 0.0, {{"u", &v, 1, 1}, {"u", &v, 1, 1}}), std::runtime_error);
  EXPECT_THROW(w.write_snapshot(0, 0.0, {{"u", nullptr, 3, 1}}), std::runtime_error);
  const std::int64_t ids[4] = {0, 1, 2, 3};
  EXPECT_THROW(w.write_snapshot(0, 0.0, {{"id", nullptr, 2, 2, ids}}), std::runtime_error);  // ids are (N)
  auto f = open_file(file());
  EXPECT_FALSE(path_exists(f, "/snapshots/000000"));  // validated before touching the file
}

TEST_F(Hdf5WriterTest, IntegerFieldsAreInt64Datasets) {
  RunWriter w(file().string(), {});
  const std::int64_t ids[3] = {7, -1, std::int64_t{1} << 40};
  const double x[3] = {0.5, 1.5, 2.5};
  w.write_snapshot(0, 0.0, {{"x", x, 3, 1}, {"id", nullptr, 3, 1, ids}});
  auto f = open_file(file());
  Id dset(H5Dopen2(f, "/snapshots/000000/id", H5P_DEFAULT), H5Dclose, "open id");
  Id type(H5Dget_type(dset), H5Tclose, "id type");
  EXPECT_EQ(H5Tget_class(type), H5T_INTEGER);
  EXPECT_EQ(H5Tget_size(type), 8u);
  std::int64_t back[3] = {0, 0, 0};
  ASSERT_GE(H5Dread(dset, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, back), 0);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(back[i], ids[i]) << i;
  EXPECT_EQ(read_dataset(f, "/snapshots/000000/id").dims, (std::vector<hsize_t>{3}));
}

TEST_F(Hdf5WriterTest, SeriesBackFillAndMissingNamesGetNaN) {
  RunWriter w(file().string(), {});
  w.append_series({{"t", 0.0}, {"energy", 1.0}});
  w.append_series({{"t", 0.5}, {"energy", 0.9}, {"mass", 5.0}});  // mass first seen at row 1
  w.append_series({{"t", 1.0}});                                   // energy and mass absent
  w.append_series({{"mass", 4.0}, {"t", 1.5}});                    // order does not matter
  EXPECT_EQ(w.series_length(), 4u);

  auto f = open_file(file());
  const Data t = read_dataset(f, "/series/t");
  EXPECT_EQ(t.dims, (std::vector<hsize_t>{4}));
  EXPECT_EQ(t.max_dims, (std::vector<hsize_t>{H5S_UNLIMITED}));
  EXPECT_TRUE(t.chunked);
  expect_values(t.values, {0.0, 0.5, 1.0, 1.5}, "t");
  expect_values(read_dataset(f, "/series/energy").values, {1.0, 0.9, kNaN, kNaN}, "energy");
  const Data m = read_dataset(f, "/series/mass");
  EXPECT_EQ(m.max_dims, (std::vector<hsize_t>{H5S_UNLIMITED}));
  expect_values(m.values, {kNaN, 5.0, kNaN, 4.0}, "mass");
}

TEST_F(Hdf5WriterTest, SeriesRowsAtOnceAreTheRowsOneByOne) {
  // append_series_rows (an output's pending rows in one write per series) against the same rows
  // appended one by one: names first seen within the batch, absent from some rows, in any order,
  // a batch crossing a chunk boundary, and a batch after single rows.
  std::vector<std::vector<std::pair<std::string, double>>> first = {{{"t", 0.0}, {"e", 1.0}}}, batch;
  for (int k = 1; k < 300; ++k) {  // across the 256-row chunk
    std::vector<std::pair<std::string, double>> row = {{"t", 0.1 * k}};
    if (k % 3 != 0) row.emplace_back("e", 1.0 / k);
    if (k >= 5 && k % 2 == 1) row.insert(row.begin(), {"late", -double(k)});
    if (k == 280) row.emplace_back("last", 3.5);
    batch.push_back(row);
  }
  const auto single = dir_ / "single.h5", rows = dir_ / "rows.h5";
  {
    RunWriter a(single.string(), {}), b(rows.string(), {});
    for (const auto& r : first) {
      a.append_series(r);
      b.append_series(r);
    }
    for (const auto& r : batch) a.append_series(r);
    b.append_series_rows(batch);
    EXPECT_EQ(a.series_length(), 300u);
    EXPECT_EQ(b.series_length(), 300u);
  }
  auto fa = open_file(single), fb = open_file(rows);
  for (const std::string name : {"t", "e", "late", "last"}) {
    const Data da = read_dataset(fa, "/series/" + name), db = read_dataset(fb, "/series/" + name);
    EXPECT_EQ(da.dims, db.dims) << name;
    EXPECT_EQ(da.max_dims, db.max_dims) << name;
    EXPECT_TRUE(db.chunked) << name;
    expect_values(db.values, da.values, name);
  }
  EXPECT_TRUE(std::isnan(read_dataset(fb, "/series/late").values[4]));
  EXPECT_EQ(read_dataset(fb, "/series/late").values[5], -5.0);
}

TEST_F(Hdf5WriterTest, ContinueKeepsTheFirstOutputsAndRows) {
  const std::vector<double> x{1.0, 2.0};
  {
    RunWriter w(file().string(), {{"status", "running"}});
    for (int k = 0; k < 4; ++k) {
      w.append_series({{"t", 0.1 * k}});
      w.write_snapshot(k, 0.1 * k, {{"x", x.data(), 2, 1}}, {{"series_rows", double(w.series_length())}});
      w.write_dataset("/profiles/00000" + std::to_string(k) + "/u", {"u", x.data(), 2, 1});
    }
    w.append_series({{"t", 0.35}});  // a row after the last snapshot
  }
  RunWriter w(file().string(), RunWriter::Continue{2, 2});  // keep outputs 0, 1 and rows 0, 1
  EXPECT_EQ(w.series_length(), 2u);
  w.append_series({{"t", 0.2}, {"e", 7.0}});
  {
    auto f = open_file(file());
    EXPECT_TRUE(path_exists(f, "/snapshots/000001"));
    EXPECT_FALSE(path_exists(f, "/snapshots/000002"));
    EXPECT_FALSE(path_exists(f, "/snapshots/000003"));
    EXPECT_TRUE(path_exists(f, "/profiles/000001/u"));
    EXPECT_FALSE(path_exists(f, "/profiles/000002"));
    expect_values(read_dataset(f, "/series/t").values, {0.0, 0.1, 0.2}, "t");
    expect_values(read_dataset(f, "/series/e").values, {kNaN, kNaN, 7.0}, "e");
    EXPECT_EQ(read_double_attr(f, "/snapshots/000001", "series_rows"), 2.0);
    EXPECT_EQ(read_string_attr(f, "/", "status").value, "running");
  }
  EXPECT_THROW(RunWriter(file().string(), RunWriter::Continue{1, 9}), std::runtime_error);  // more rows than written
  EXPECT_THROW(RunWriter(file().string(), RunWriter::Continue{0, 0}), std::runtime_error);
  EXPECT_THROW(RunWriter((dir_ / "absent.h5").string(), RunWriter::Continue{1, 1}), std::runtime_error);
  EXPECT_THROW(w.write_snapshot(5, 0.5, {{"x", x.data(), 2, 1}}, {{"time", 1.0}}), std::runtime_error);
}

TEST_F(Hdf5WriterTest, SeriesManyRowsCrossChunkBoundary) {
  RunWriter w(file().string(), {});
  const std::size_t n = 600;
  std::vector<double> expected;
  for (std::size_t i = 0; i < n; ++i) {
    w.append_series({{"step", static_cast<double>(i)}});
    expected.push_back(static_cast<double>(i));
  }
  w.append_series({{"late", -1.0}});
  expected.push_back(kNaN);
  std::vector<double> late(n, kNaN);
  late.push_back(-1.0);

  auto f = open_file(file());
  expect_values(read_dataset(f, "/series/step").values, expected, "step");
  expect_values(read_dataset(f, "/series/late").values, late, "late");
}

TEST_F(Hdf5WriterTest, SeriesRejectsInvalidNames) {
  RunWriter w(file().string(), {});
  EXPECT_THROW(w.append_series({{"a/b", 1.0}}), std::runtime_error);
  EXPECT_THROW(w.append_series({{"", 1.0}}), std::runtime_error);
  EXPECT_THROW(w.append_series({{".", 1.0}}), std::runtime_error);
  EXPECT_THROW(w.append_series({{"x", 1.0}, {"x", 2.0}}), std::runtime_error);
  EXPECT_THROW(w.append_series({{"ok", 1.0}, {"bad/name", 2.0}}), std::runtime_error);
  EXPECT_EQ(w.series_length(), 0u);
  {
    auto f = open_file(file());
    EXPECT_FALSE(path_exists(f, "/series/ok"));  // nothing written by a rejected call
  }
  w.append_series({{"ok", 3.0}});
  auto f = open_file(file());
  expect_values(read_dataset(f, "/series/ok").values, {3.0}, "ok");
}

TEST_F(Hdf5WriterTest, WriteDatasetCreatesIntermediateGroupsAndReplaces) {
  RunWriter w(file().string(), {});
  const std::vector<double> u = {1.0, 2.0, 3.0, 4.0};
  w.write_dataset("/profiles/000003/u_vertical", {"ignored", u.data(), 4, 1});
  w.write_dataset("/profiles/000003/uv", {"", u.data(), 2, 2});
  w.write_dataset("/top", {"", u.data(), 1, 1});

  {
    auto f = open_file(file());
    EXPECT_TRUE(is_group(f, "/profiles"));
    EXPECT_TRUE(is_group(f, "/profiles/000003"));
    const Data d = read_dataset(f, "/profiles/000003/u_vertical");
    EXPECT_EQ(d.dims, (std::vector<hsize_t>{4}));
    expect_values(d.values, u, "u_vertical");
    EXPECT_EQ(read_dataset(f, "/profiles/000003/uv").dims, (std::vector<hsize_t>{2, 2}));
    expect_values(read_dataset(f, "/top").values, {1.0}, "top");
  }

  const std::vector<double> r = {7.0, 8.0};
  w.write_dataset("/profiles/000003/u_vertical", {"", r.data(), 1, 2});
  w.write_dataset("/profiles/000003/uv", {"", nullptr, 0, 1});
  auto f = open_file(file());
  const Data d = read_dataset(f, "/profiles/000003/u_vertical");
  EXPECT_EQ(d.dims, (std::vector<hsize_t>{1, 2}));
  expect_values(d.values, r, "u_vertical replaced");
  EXPECT_EQ(read_dataset(f, "/profiles/000003/uv").dims, (std::vector<hsize_t>{0}));
}

TEST_F(Hdf5WriterTest, WriteDatasetRejectsBadPaths) {
  RunWriter w(file().string(), {});
  const double v = 1.0;
  const Field field{"", &v, 1, 1};
  for (const std::string p : {"", "/", "relative/name", "/a//b", "/a/b/", "/a/./b"})
    EXPECT_THROW(w.write_dataset(p, field), std::runtime_error) << "'" << p << "'";
  // Never replaces a group.
  EXPECT_THROW(w.write_dataset("/snapshots", field), std::runtime_error);
  // Cannot create below a dataset.
  w.write_dataset("/d", field);
  EXPECT_THROW(w.write_dataset("/d/child", field), std::runtime_error);
  auto f = open_file(file());
  EXPECT_TRUE(is_group(f, "/snapshots"));
}

TEST_F(Hdf5WriterTest, UnwritablePathThrowsWithPath) {
  const std::string bad = (dir_ / "no_such_directory" / "run.h5").string();
  try {
    RunWriter w(bad, {{"status", "x"}});
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

TEST_F(Hdf5WriterTest, FileRemovedBetweenCallsThrowsWithPath) {
  RunWriter w(file().string(), {});
  fs::remove(file());
  const double v = 1.0;
  auto expect_path_error = [&](auto&& call) {
    try {
      call();
      ADD_FAILURE() << "expected std::runtime_error";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(file().string()), std::string::npos) << e.what();
    }
  };
  expect_path_error([&] { w.set_root_attribute("a", 1.0); });
  expect_path_error([&] { w.set_root_attribute("a", std::string("b")); });
  expect_path_error([&] { w.write_snapshot(0, 0.0, {{"u", &v, 1, 1}}); });
  expect_path_error([&] { w.append_series({{"t", 0.0}}); });
  expect_path_error([&] { w.write_dataset("/p/q", {"", &v, 1, 1}); });
  EXPECT_EQ(w.series_length(), 0u);
}

// A process killed between calls leaves a readable file with every completed output.
TEST_F(Hdf5WriterTest, FileSurvivesSigkillBetweenCalls) {
  const std::string path = file().string();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0) << "fork failed";
  if (pid == 0) {
    try {
      RunWriter w(path, {{"status", "running"}});
      const std::vector<double> a = {1.0, 2.0, 3.0};
      const std::vector<double> x = {0.0, 0.5, 1.0, 1.5};
      w.write_snapshot(0, 0.0, {{"a", a.data(), 3, 1}, {"x", x.data(), 2, 2}});
      w.append_series({{"t", 0.0}, {"e", 10.0}});
      w.write_snapshot(1, 0.25, {{"a", x.data(), 4, 1}});
      w.append_series({{"t", 0.25}, {"e", 9.5}});
    } catch (...) {
      ::_exit(3);
    }
    std::raise(SIGKILL);
    ::_exit(4);  // not reached
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with code " << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
  ASSERT_EQ(WTERMSIG(status), SIGKILL);

  auto f = open_file(file());
  EXPECT_EQ(read_string_attr(f, "/", "status").value, "running");
  EXPECT_EQ(read_double_attr(f, "/snapshots/000000", "time"), 0.0);
  expect_values(read_dataset(f, "/snapshots/000000/a").values, {1.0, 2.0, 3.0}, "s0/a");
  const Data x = read_dataset(f, "/snapshots/000000/x");
  EXPECT_EQ(x.dims, (std::vector<hsize_t>{2, 2}));
  expect_values(x.values, {0.0, 0.5, 1.0, 1.5}, "s0/x");
  EXPECT_EQ(read_double_attr(f, "/snapshots/000001", "time"), 0.25);
  expect_values(read_dataset(f, "/snapshots/000001/a").values, {0.0, 0.5, 1.0, 1.5}, "s1/a");
  const Data t = read_dataset(f, "/series/t");
  EXPECT_EQ(t.dims, (std::vector<hsize_t>{2}));
  expect_values(t.values, {0.0, 0.25}, "t");
  expect_values(read_dataset(f, "/series/e").values, {10.0, 9.5}, "e");
}

TEST_F(Hdf5WriterTest, AReaderHoldingTheFileOpenDoesNotStopTheWriter) {
  // h5py (or any HDF5 reader) holding the run file open keeps a file lock; a plain H5Fopen for
  // writing then fails at once. The writer waits briefly, then writes without the lock.
  const std::string path = file().string();
  RunWriter w(path, {{"status", "running"}});
  w.append_series({{"t", 0.0}});
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0) << "fork failed";
  if (pid == 0) {  // the reader: open read-only, say so, hold it until killed
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const char c = f >= 0 ? 'y' : 'n';
    if (::write(ready[1], &c, 1) != 1) ::_exit(2);
    ::pause();
    ::_exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  ASSERT_EQ(c, 'y') << "the reader could not open the file";
  EXPECT_NO_THROW(w.append_series({{"t", 1.0}}));
  EXPECT_NO_THROW(w.set_root_attribute("status", "completed"));
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  ::close(ready[0]);
  ::close(ready[1]);
  auto f = open_file(file());
  expect_values(read_dataset(f, "/series/t").values, {0.0, 1.0}, "t");
  EXPECT_EQ(read_string_attr(f, "/", "status").value, "completed");
}

}  // namespace

namespace {
// The file type's class and size of a dataset.
std::pair<H5T_class_t, std::size_t> dataset_type(hid_t file, const std::string& path) {
  Id dset(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose, "open dataset " + path);
  Id type(H5Dget_type(dset), H5Tclose, "type " + path);
  return {H5Tget_class(type), H5Tget_size(type)};
}
}  // namespace

TEST_F(Hdf5WriterTest, WallsAreSharedPointsLineCellsAndWallIndices) {
  // An open polyline (wall 0, three segments) and a separate closed square (wall 1): the joints are
  // stored once, the square's last segment closes on its first point.
  const std::vector<fvpm::WallSegment> segments = {
      {{0, 1}, {0, 0}, 0}, {{0, 0}, {1, 0}, 0}, {{1, 0}, {1, 1}, 0},
      {{2, 0}, {3, 0}, 1}, {{3, 0}, {3, 1}, 1}, {{3, 1}, {2, 1}, 1}, {{2, 1}, {2, 0}, 1}};
  const fvpm::WallLines walls = fvpm::wall_lines(segments);
  ASSERT_EQ(walls.point_count(), 8u);
  ASSERT_EQ(walls.line_count(), 7u);
  RunWriter w(file().string(), {});
  w.write_walls(3, walls);
  auto f = open_file(file());
  const Data p = read_dataset(f, "/walls/000003/points"), l = read_dataset(f, "/walls/000003/lines"),
             k = read_dataset(f, "/walls/000003/wall");
  EXPECT_EQ(p.dims, (std::vector<hsize_t>{8, 2}));
  EXPECT_EQ(l.dims, (std::vector<hsize_t>{7, 2}));
  EXPECT_EQ(k.dims, (std::vector<hsize_t>{7}));
  expect_values(p.values, {0, 1, 0, 0, 1, 0, 1, 1, 2, 0, 3, 0, 3, 1, 2, 1}, "points");
  expect_values(l.values, {0, 1, 1, 2, 2, 3, 4, 5, 5, 6, 6, 7, 7, 4}, "lines");
  expect_values(k.values, {0, 0, 0, 1, 1, 1, 1}, "wall");
  EXPECT_EQ(dataset_type(f, "/walls/000003/points"), std::make_pair(H5T_FLOAT, std::size_t{8}));
  EXPECT_EQ(dataset_type(f, "/walls/000003/lines"), std::make_pair(H5T_INTEGER, std::size_t{8}));
  EXPECT_EQ(dataset_type(f, "/walls/000003/wall"), std::make_pair(H5T_INTEGER, std::size_t{4}));
  fvpm::WallLines bad = walls;
  bad.lines[3] = 8;  // beyond the points
  EXPECT_THROW(w.write_walls(4, bad), std::runtime_error);
  EXPECT_THROW(w.write_walls(-1, walls), std::runtime_error);
}

TEST_F(Hdf5WriterTest, ContinueDropsTheWallsOfDroppedSnapshots) {
  const std::vector<double> x{1.0, 2.0};
  const fvpm::WallLines walls = fvpm::wall_lines({{{0, 0}, {1, 0}, 0}});
  {
    RunWriter w(file().string(), {{"status", "running"}});
    for (int k = 0; k < 3; ++k) {
      w.append_series({{"t", 0.1 * k}});
      w.write_snapshot(k, 0.1 * k, {{"x", x.data(), 2, 1}});
      w.write_walls(k, walls);
    }
  }
  RunWriter w(file().string(), RunWriter::Continue{2, 2});
  auto f = open_file(file());
  EXPECT_TRUE(path_exists(f, "/walls/000001/lines"));
  EXPECT_FALSE(path_exists(f, "/walls/000002"));
}

TEST_F(Hdf5WriterTest, AWriteThatFailsInsideHdf5LeavesTheFileAsItWasAndTheProcessExitsCleanly) {
  // Datasets larger than the room reserved for their session (write_dataset() gets no size hint)
  // on a 256 KiB tmpfs: HDF5 itself runs into the full disk. The call throws naming the file,
  // the file keeps what the earlier sessions wrote, no side copy is left, and the process exits
  // normally (HDF5 1.10's exit handler used to crash on the file it could not close).
  const fs::path small = dir_ / "small";
  fs::create_directories(small);
  if (::mount("tmpfs", small.c_str(), "tmpfs", 0, "size=256k") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs on " << small << ": " << std::strerror(errno);
  struct Unmount {
    const fs::path& p;
    ~Unmount() { ::umount2(p.c_str(), MNT_DETACH); }
  } unmount{small};
  const std::string path = (small / "run.h5").string();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0) << "fork failed";
  if (pid == 0) {
    int code = 0;
    try {
      RunWriter w(path, {{"status", "running"}});
      const std::vector<double> a = {1.0, 2.0, 3.0};
      w.write_snapshot(0, 0.0, {{"a", a.data(), 3, 1}});
      w.append_series({{"t", 0.0}});
      // A snapshot of 4096 particles (64 KiB per field, 10 fields) in a batch opened without a
      // size hint: HDF5 fails while closing one of the datasets, as on a real full disk.
      const std::vector<double> part(8192, 1.0);
      std::vector<Field> fields;
      for (char k = '0'; k <= '9'; ++k) fields.push_back({std::string("f") + k, part.data(), 4096, 2});
      try {
        RunWriter::Batch batch(w);
        std::vector<std::pair<std::string, double>> row;
        for (int k = 0; k < 40; ++k) row.push_back({std::string(1, char('a' + k % 26)) + char('a' + k / 26), 1.0});
        w.append_series(row);
        w.write_snapshot(1, 0.5, fields, {{"step", 3.0}});
        batch.commit();
        code = 5;  // no error
      } catch (const std::runtime_error& e) {
        const std::string m = e.what();
        if (m.find(path + ": ") == std::string::npos || m.find("No space left on device") == std::string::npos)
          code = 6;
      }
      if (w.series_length() != 1) code = 7;  // the dropped session's row is forgotten too
    } catch (...) {
      code = 8;
    }
    std::exit(code);  // the normal exit path, with every exit handler
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "child killed by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  ASSERT_EQ(WEXITSTATUS(status), 0) << "5: no error, 6: message without the file or reason, 7: rows, 8: other";
  EXPECT_FALSE(fs::exists(path + ".part"));
  auto f = open_file(path);
  EXPECT_EQ(read_string_attr(f, "/", "status").value, "running");
  expect_values(read_dataset(f, "/snapshots/000000/a").values, {1.0, 2.0, 3.0}, "s0/a");
  expect_values(read_dataset(f, "/series/t").values, {0.0}, "t");
  EXPECT_LE(H5Lexists(f, "/big", H5P_DEFAULT), 0);
}
