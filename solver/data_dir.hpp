// Where the project's data is found at run time: the shipped case files (cases/), the studies
// (verification/studies/), the reference tables (reference/), the tolerance bands (tolerances.toml)
// and the user scripts (scripts/, study_figures.py). No source or build path is compiled in; the
// folder is, in this order,
//   1. $FVPM_DATA_DIR, if set (it must then exist);
//   2. the first share/fvpm-lab found beside the binary that holds this code or in one of its 4
//      parent folders, nearest first: build/share/fvpm-lab for build/fvpm and the Python module in
//      build/python/ (CMake makes it from links into the source tree), PREFIX/share/fvpm-lab for an
//      installed PREFIX/bin/fvpm and PREFIX/lib/python3/dist-packages/fvpm/_core*.so.
// The binary is the shared object this code is linked into (the Python module) and the executable.
#pragma once

#include <string>

namespace fvpm {

// The data folder; throws std::runtime_error naming every path tried if none exists.
std::string data_dir();

// data_dir() + "/" + name.
std::string data_path(const std::string& name);

}  // namespace fvpm
