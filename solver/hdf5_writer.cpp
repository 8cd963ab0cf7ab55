// HDF5 run-file writer. See hdf5_writer.hpp for the layout.
//
// Every public call runs in a session (its own, or the Batch it is called in): a side copy of the
// file with room reserved (solver/side_file.hpp), opened on the HDF5 layer, written, closed
// (Hdf5File::close(), checked) and renamed over the file. An exception closes whatever is still
// open and removes the side copy.
#include "solver/hdf5_writer.hpp"

#include <algorithm>
#include <filesystem>
#include <limits>
#include <optional>
#include <string_view>
#include <unordered_map>

#include "solver/hdf5_file.hpp"
#include "solver/run_file_schema.hpp"
#include "solver/side_file.hpp"

namespace fvpm {
namespace {

[[noreturn]] void fail_early(const std::string& path, const std::string& what) { throw Hdf5Error(path + ": " + what); }

// A single link name: non-empty, no '/', no NUL, not ".".
bool valid_link_name(std::string_view name) {
  return !name.empty() && name != "." && name.find('/') == std::string_view::npos &&
         name.find('\0') == std::string_view::npos;
}

void check_field(const std::string& path, const std::string& label, const Field& field) {
  if (field.integers != nullptr && field.cols != 1) fail_early(path, label + ": an integer field has one column");
  if (field.cols == 0) fail_early(path, label + ": cols must be at least 1");
  if (field.rows > std::numeric_limits<std::size_t>::max() / field.cols)
    fail_early(path, label + ": rows x cols overflows");
  if (field.rows > 0 && field.data == nullptr && field.integers == nullptr) fail_early(path, label + ": data is null");
}

void write_field(Hdf5File& f, const std::string& dataset, const Field& field) {
  if (field.integers != nullptr) f.write(dataset, field.integers, field.rows);
  else f.write(dataset, field.data, field.rows, field.cols);
}

std::string series_path(const std::string& name) { return std::string(kSeriesGroup) + "/" + name; }

// Room reserved beyond the copy for a session: the larger of what the previous one added and
// what the caller expects, plus this margin (metadata).
constexpr std::uintmax_t kReserveMargin = 64 * 1024;

std::uintmax_t size_of(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t n = std::filesystem::file_size(path, ec);
  return ec ? 0 : n;
}

}  // namespace

// ---- sessions ----

struct RunWriter::Session {
  explicit Session(const std::string& target) : side(target) {}
  SideFile side;
  std::optional<Hdf5File> file;  // destroyed (closed) before the side copy is removed
  std::uintmax_t size_before = 0;
  std::size_t rows_before = 0;   // the writer's state to restore if the session is dropped
  std::vector<std::string> names_before;
};

RunWriter::RunWriter(RunWriter&&) noexcept = default;
RunWriter::~RunWriter() = default;

void RunWriter::open_session(std::uintmax_t expected_bytes) {
  // A file that has gone (removed by someone) is an error, not a fresh start: the copy fails.
  auto s = std::make_unique<Session>(path_);
  s->side.prepare(std::max(last_growth_, expected_bytes) + kReserveMargin, true);
  s->size_before = size_of(path_);
  s->file.emplace(Hdf5File::open(s->side.path(), Hdf5File::Access::write, path_));
  s->rows_before = rows_;
  s->names_before = series_names_;
  session_ = std::move(s);
}

void RunWriter::commit_session() {
  try {
    session_->file->close();
    const std::uintmax_t after = size_of(session_->side.path());
    session_->side.publish();
    last_growth_ = after > session_->size_before ? after - session_->size_before : 0;
    session_.reset();
  } catch (...) {
    drop_session();
    throw;
  }
}

void RunWriter::drop_session() noexcept {
  if (!session_) return;
  rows_ = session_->rows_before;
  series_names_ = std::move(session_->names_before);
  session_.reset();
}

Hdf5File& RunWriter::file() { return *session_->file; }

RunWriter::Batch::Batch(RunWriter& writer, std::uintmax_t expected_bytes)
    : writer_(writer), owner_(!writer.session_) {
  if (owner_) writer_.open_session(expected_bytes);
}

RunWriter::Batch::~Batch() {
  if (owner_ && !done_) writer_.drop_session();
}

void RunWriter::Batch::commit() {
  if (!owner_ || done_) return;
  done_ = true;
  writer_.commit_session();
}

// ---- the calls ----

RunWriter::RunWriter(std::string path, const std::vector<std::pair<std::string, std::string>>& root_attributes)
    : path_(std::move(path)) {
  // Created on the side copy and renamed into place: an existing file of that name is replaced
  // only once the new one is complete.
  auto s = std::make_unique<Session>(path_);
  s->side.prepare(0, false);
  s->file.emplace(Hdf5File::create(s->side.path(), path_));
  session_ = std::move(s);
  Hdf5File& f = file();
  for (const auto& [name, value] : root_attributes) f.set_attribute("/", name, value);
  f.create_group(std::string(kSnapshotsGroup));
  f.create_group(std::string(kSeriesGroup));
  commit_session();
}

RunWriter::RunWriter(std::string path, Continue keep) : path_(std::move(path)) {
  if (keep.outputs < 1) fail_early(path_, "a continued run must keep at least its first output");
  Batch batch(*this);
  Hdf5File& f = file();
  for (const std::string_view group : {kSnapshotsGroup, kWallsGroup, kProfilesGroup})
    for (const std::string& name : f.links(std::string(group)))
      if (output_index(name) >= keep.outputs) f.remove(std::string(group) + "/" + name);
  for (const std::string& name : f.links(std::string(kSeriesGroup))) {
    const std::string ds = series_path(name);
    const std::size_t n = f.series_length(ds);
    if (n < keep.series_rows)
      f.fail(ds, "has " + std::to_string(n) + " rows, fewer than the " + std::to_string(keep.series_rows) + " kept");
    if (n > keep.series_rows) f.truncate_series(ds, keep.series_rows);
    series_names_.push_back(name);
  }
  rows_ = keep.series_rows;
  batch.commit();
}

void RunWriter::set_root_attribute(const std::string& name, const std::string& value) {
  Batch batch(*this);
  Hdf5File& f = file();
  f.set_attribute("/", name, value);
  batch.commit();
}

void RunWriter::set_root_attribute(const std::string& name, double value) {
  Batch batch(*this);
  Hdf5File& f = file();
  f.set_attribute("/", name, value);
  batch.commit();
}

void RunWriter::write_snapshot(int index, double time, const std::vector<Field>& fields,
                               const std::vector<std::pair<std::string, double>>& attributes) {
  if (index < 0 || index > kMaxOutputIndex)
    fail_early(path_, "snapshot index " + std::to_string(index) + " out of range");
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
  const std::string group = output_group(kSnapshotsGroup, index);

  std::uintmax_t bytes = 0;
  for (const Field& field : fields) bytes += field.rows * field.cols * sizeof(double);
  Batch batch(*this, bytes);
  Hdf5File& f = file();
  f.remove(group);
  f.create_group(group);
  f.set_attribute(group, "time", time);
  for (const auto& [name, value] : attributes) f.set_attribute(group, name, value);
  for (const Field& field : fields) write_field(f, group + "/" + field.name, field);
  batch.commit();
}

void RunWriter::write_walls(int index, const WallLines& walls) {
  if (index < 0 || index > kMaxOutputIndex) fail_early(path_, "walls index " + std::to_string(index) + " out of range");
  const std::size_t M = walls.point_count(), K = walls.line_count();
  if (walls.points.size() != 2 * M || walls.lines.size() != 2 * K)
    fail_early(path_, "walls: points and lines must have two columns, and one line per wall entry");
  for (const std::int64_t p : walls.lines)
    if (p < 0 || std::size_t(p) >= M) fail_early(path_, "walls: line point index " + std::to_string(p) + " out of range");
  const std::string group = output_group(kWallsGroup, index);

  Batch batch(*this, (2 * M + 2 * K) * sizeof(double) + K * sizeof(std::int32_t));
  Hdf5File& f = file();
  f.remove(group);
  f.create_group(group);
  f.write(group + "/points", walls.points.data(), M, 2);
  f.write(group + "/lines", walls.lines.data(), K, 2);
  f.write(group + "/wall", walls.wall.data(), K);
  batch.commit();
}

void RunWriter::append_series(const std::vector<std::pair<std::string, double>>& values) { append_series_rows({values}); }

void RunWriter::append_series_rows(const std::vector<std::vector<std::pair<std::string, double>>>& rows) {
  for (const auto& values : rows)
    for (std::size_t i = 0; i < values.size(); ++i) {
      const std::string& name = values[i].first;
      if (!valid_link_name(name)) fail_early(path_, "invalid series name '" + name + "'");
      for (std::size_t j = 0; j < i; ++j)
        if (values[j].first == name) fail_early(path_, "duplicate series name '" + name + "'");
    }
  if (rows.empty()) return;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t first = rows_, k = rows.size(), new_length = first + k;
  // The columns of the new rows: the known series, then new ones in the order first seen (as
  // row-by-row appends would create them), NaN where a row lacks the name.
  std::vector<std::string> names = series_names_;
  std::unordered_map<std::string, std::size_t> column_of;
  for (std::size_t c = 0; c < names.size(); ++c) column_of.emplace(names[c], c);
  std::vector<std::size_t> first_seen(names.size(), 0);
  std::vector<std::vector<double>> columns(names.size(), std::vector<double>(k, nan));
  for (std::size_t r = 0; r < k; ++r)
    for (const auto& [name, value] : rows[r]) {
      auto [it, added] = column_of.emplace(name, names.size());
      if (added) {
        names.push_back(name);
        first_seen.push_back(r);
        columns.emplace_back(k, nan);
      }
      columns[it->second][r] = value;
    }

  Batch batch(*this);
  Hdf5File& f = file();
  // Known series: grow to the new length (absolute, so a retried call after a failure is
  // harmless) and write the rows' values.
  const std::size_t known = series_names_.size();
  for (std::size_t c = 0; c < known; ++c)
    f.write_series_rows(series_path(names[c]), new_length, first, columns[c].data(), k);
  // New series: created at the new length, NaN for the rows before their first.
  for (std::size_t c = known; c < names.size(); ++c) {
    std::vector<double> column(first + first_seen[c], nan);
    column.insert(column.end(), columns[c].begin() + std::ptrdiff_t(first_seen[c]), columns[c].end());
    f.create_series(series_path(names[c]), column);
    series_names_.push_back(names[c]);  // (restored if the session is dropped)
  }
  batch.commit();
  rows_ = new_length;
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

  Batch batch(*this);
  Hdf5File& f = file();
  if (f.exists(path)) {
    if (!f.is_dataset(path)) f.fail(path, "exists and is not a dataset; refusing to replace it");
    f.remove(path);
  }
  write_field(f, path, field);
  batch.commit();
}

}  // namespace fvpm
