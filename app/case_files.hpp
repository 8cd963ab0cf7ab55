// `fvpm cases --files`: where the shipped case files are, so that a user can copy one and edit it.
#pragma once

namespace fvpm {

// Prints the cases/ folder of the data folder (solver/data_dir.hpp), then each shipped case file
// (*.toml) in it, one absolute path a line, sorted. Returns the process exit status
// (app/simulation.hpp, ExitStatus): 1 if the data folder or its cases/ is missing.
int case_files_command();

}  // namespace fvpm
