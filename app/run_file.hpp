// Reading back what `fvpm run` wrote (README.md, "Output"): the root attributes, the /series/
// time histories, and single snapshots and datasets (for `fvpm resume`). The figure scripts read
// the files with h5py.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace fvpm {

struct RunFile {
  std::map<std::string, std::string> text;    // string root attributes (status, failure_reason, ...)
  std::map<std::string, double> number;       // numeric root attributes (dx, wall_time, failure_time, ...)
  std::map<std::string, std::vector<double>> series;
  bool has_profiles = false;

  std::string text_or(const std::string& k, const std::string& def) const;
  double number_or(const std::string& k, double def) const;
};

// Throws std::runtime_error naming the file if it cannot be read as an HDF5 run file.
RunFile read_run_file(const std::string& path);

struct Snapshot {
  int index = -1;
  std::map<std::string, double> attributes;  // time, and step, series_rows, ... where written
  struct Data {
    std::size_t rows = 0, cols = 1;
    std::vector<double> values;  // row-major
  };
  std::map<std::string, Data> fields;
};

// Highest /snapshots/NNNNNN index, or -1 if there is none.
int last_snapshot_index(const std::string& path);
// Reads /snapshots/%06d (every dataset and numeric attribute). Throws naming the file if missing.
Snapshot read_snapshot(const std::string& path, int index);
// Reads a dataset of doubles at an absolute path; false if it does not exist.
bool read_dataset(const std::string& path, const std::string& dataset, Snapshot::Data& out);

}  // namespace fvpm
