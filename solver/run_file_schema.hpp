// The run file's schema in one place (README.md, "Output"): the schema version, the group names,
// and the table of snapshot fields. A field's label is its dataset name in /snapshots/NNNNNN/, the
// name of the fvpm.Simulation property that returns it and the name in the Python docstring.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "solver/solver.hpp"

namespace fvpm {

// 1: fields without momentum, snapshots with the time only; 2: momentum and the resume attributes
// (step, dt, correction_speed_bound, series_rows); 3: the particle id dataset `id`; 4: the walls of
// every snapshot (/walls/NNNNNN/points, lines, wall) and the root attribute support_radius.
inline constexpr int kSchemaVersion = 4;
inline constexpr int kOldestReadableSchema = 1;

inline constexpr std::string_view kSnapshotsGroup = "/snapshots";
inline constexpr std::string_view kProfilesGroup = "/profiles";
inline constexpr std::string_view kSeriesGroup = "/series";
inline constexpr std::string_view kEventsGroup = "/events";
inline constexpr std::string_view kWallsGroup = "/walls";  // /walls/NNNNNN/{points, lines, wall} (schema 4)
inline constexpr int kMaxOutputIndex = 999999;  // output groups are named by six digits

// "/snapshots/000003" for (kSnapshotsGroup, 3); throws std::out_of_range beyond kMaxOutputIndex.
std::string output_group(std::string_view root, int index);
// The output index of a group name "000003", or -1 if the name is not six digits.
int output_index(std::string_view name);

// A per-particle field of a snapshot: shape (N) with one component, else (N, 2) (Eigen's 2 x N
// column-major storage is exactly an N x 2 row-major array); doubles, or 64-bit integers.
struct SnapshotField {
  std::string_view name;
  int components;
  std::string_view description;
  const double* (*real)(const Solver&);             // nullptr for an integer field
  const std::int64_t* (*integers)(const Solver&);   // nullptr for a real field
};

// In the order written: position, velocity, transport_velocity, correction_velocity, momentum,
// pressure, density, volume, mass, id.
const std::vector<SnapshotField>& snapshot_fields();

}  // namespace fvpm
