#include "solver/data_dir.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace fs = std::filesystem;

namespace fvpm {

namespace {

constexpr const char* kDataEnv = "FVPM_DATA_DIR";
constexpr const char* kDataSubdir = "share/fvpm-lab";
// Parent folders searched above a binary's own: 4 reach PREFIX from the deepest installed binary,
// PREFIX/lib/python3/dist-packages/fvpm/_core*.so (and build/ from build/python/fvpm/).
constexpr int kParentLevels = 4;

// Folders of the binaries to search from: the object holding this function (dladdr: the Python
// module when loaded by Python) and the running executable.
std::vector<fs::path> binary_dirs() {
  std::vector<fs::path> dirs;
  std::error_code ec;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&binary_dirs), &info) != 0 && info.dli_fname != nullptr) {
    const fs::path p(info.dli_fname);
    if (p.is_absolute()) dirs.push_back(fs::weakly_canonical(p, ec).parent_path());
  }
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && (dirs.empty() || dirs.front() != exe.parent_path())) dirs.push_back(exe.parent_path());
  return dirs;
}

}  // namespace

std::string data_dir() {
  if (const char* e = std::getenv(kDataEnv)) {
    if (fs::is_directory(e)) return e;
    throw std::runtime_error(std::string("fvpm data folder not found: $") + kDataEnv + " = '" + e +
                             "' is not a folder");
  }
  std::string tried;
  for (const fs::path& dir : binary_dirs()) {
    fs::path base = dir;
    for (int level = 0; level <= kParentLevels; ++level) {
      const fs::path candidate = base / kDataSubdir;
      if (fs::is_directory(candidate)) return candidate.string();
      tried += "\n  " + candidate.string();
      if (!base.has_relative_path()) break;  // reached /
      base = base.parent_path();
    }
  }
  throw std::runtime_error(std::string("fvpm data folder share/fvpm-lab (cases/, reference/, tolerances.toml, ...) not found; "
                                       "tried:") +
                           tried + "\n  set $" + kDataEnv + " to it (README.md, \"Data files\")");
}

std::string data_path(const std::string& name) { return data_dir() + "/" + name; }

}  // namespace fvpm
