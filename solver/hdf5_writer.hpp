// One HDF5 file per run, written through the HDF5 layer (solver/hdf5_file.hpp). Layout (the
// schema is documented in README.md, "Output"; names in solver/run_file_schema.hpp):
//   /                attributes: schema_version, code_version, case_type, correction_type,
//                    case_file (resolved TOML text), status, plus any set_root_attribute()
//   /snapshots/NNNNNN  attribute time; datasets (N) or (N x 2), row-major doubles, or (N) int64
//   /walls/NNNNNN    the walls at snapshot NNNNNN's time: points (M x 2), lines (K x 2) int64, wall (K) int32
//   /series/<name>   1-D extendible datasets, one entry per append_series() call
//   /<group>/<name>  free-form datasets via write_dataset() (e.g. /profiles)
//   Snapshot groups may carry further numeric attributes (write_snapshot()'s attributes).
//
// Crash safety: the file is never modified in place. Each write session (one call, or every call
// made while a Batch lives, e.g. everything of one output) runs on a side copy "<file>.part"
// (solver/side_file.hpp) with room reserved for it beforehand, and is published by renaming
// the copy over the file once HDF5 has closed it. A process killed at any moment, a full disk
// or any other write failure therefore leaves the file as the last completed session left it:
// an HDF5 file closed by HDF5 holding every completed output. Errors throw (Hdf5Error or
// std::runtime_error) naming the file and the object; the session's changes are then dropped.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "solver/wall_lines.hpp"

namespace fvpm {

class Hdf5File;

struct Field {
  std::string name;
  const double* data;  // row-major, rows x cols
  std::size_t rows;
  std::size_t cols;  // 1 -> dataset shape (rows), otherwise (rows, cols)
  const std::int64_t* integers = nullptr;  // instead of data: an int64 dataset of shape (rows), cols = 1
};

class RunWriter {
 public:
  // Creates (truncates) the file, writes the string root attributes, creates /snapshots and /series.
  RunWriter(std::string path, const std::vector<std::pair<std::string, std::string>>& root_attributes);

  // Re-opens an existing run file to continue it (`fvpm resume`): keeps the first `outputs`
  // outputs (snapshots, their walls and profiles 0 .. outputs-1) and the first `series_rows` rows of every
  // /series/ dataset, and deletes whatever was written after them (by a run killed between two
  // outputs). Root attributes are left as they are.
  struct Continue {
    explicit Continue(int outputs_kept, std::size_t rows_kept) : outputs(outputs_kept), series_rows(rows_kept) {}
    int outputs;
    std::size_t series_rows;
  };
  RunWriter(std::string path, Continue keep);

  void set_root_attribute(const std::string& name, const std::string& value);
  void set_root_attribute(const std::string& name, double value);

  // Writes /snapshots/%06d with attribute "time", the given numeric attributes and one dataset per field.
  void write_snapshot(int index, double time, const std::vector<Field>& fields,
                      const std::vector<std::pair<std::string, double>>& attributes = {});

  // Writes (replaces) /walls/%06d: datasets points, lines and wall (solver/wall_lines.hpp).
  void write_walls(int index, const WallLines& walls);

  // Appends one row to every /series/<name>. Names first seen later are back-filled with NaN;
  // names missing from a later call get NaN for that row. All series keep equal length.
  void append_series(const std::vector<std::pair<std::string, double>>& values);
  // The same as append_series() for each row in turn, with one extension and one write per series
  // (instead of one per row and series).
  void append_series_rows(const std::vector<std::vector<std::pair<std::string, double>>>& rows);

  // Writes (replaces) a dataset at an absolute path such as "/profiles/000003/u_vertical".
  // Intermediate groups are created.
  void write_dataset(const std::string& path, const Field& field);

  const std::string& path() const { return path_; }
  std::size_t series_length() const { return rows_; }

  // Groups the writer's calls made while it lives into one session (one copy, one rename):
  // commit() publishes them; leaving without commit() (an exception) drops them, and the file
  // is as it was before the batch. Nested batches join the outer one. expected_bytes: what the
  // batch will add at most, as far as the caller knows (the room reserved is the larger of it and
  // what the previous session added, plus a margin).
  class Batch {
   public:
    explicit Batch(RunWriter& writer, std::uintmax_t expected_bytes = 0);
    ~Batch();
    Batch(const Batch&) = delete;
    Batch& operator=(const Batch&) = delete;
    void commit();

   private:
    RunWriter& writer_;
    bool owner_, done_ = false;
  };

  RunWriter(RunWriter&&) noexcept;
  ~RunWriter();

 private:
  struct Session;
  void open_session(std::uintmax_t expected_bytes);
  void commit_session();
  void drop_session() noexcept;
  Hdf5File& file();

  std::string path_;
  std::size_t rows_ = 0;
  std::vector<std::string> series_names_;
  std::unique_ptr<Session> session_;
  std::uintmax_t last_growth_ = 0;  // bytes the last session added: the next one's reserve
};

}  // namespace fvpm
