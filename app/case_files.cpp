#include "app/case_files.hpp"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "app/simulation.hpp"
#include "solver/data_dir.hpp"

namespace fs = std::filesystem;

namespace fvpm {

int case_files_command() {
  fs::path dir;
  try {
    dir = fs::absolute(data_path("cases")).lexically_normal();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fvpm: error: %s\n", e.what());
    return kExitError;
  }
  std::error_code ec;
  std::vector<std::string> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".toml" && entry.is_regular_file()) files.push_back(entry.path().string());
  }
  if (ec) {
    std::fprintf(stderr, "fvpm: error: cannot read the case folder '%s': %s\n", dir.c_str(), ec.message().c_str());
    return kExitError;
  }
  std::sort(files.begin(), files.end());
  std::printf("%s\n", dir.c_str());
  for (const std::string& f : files) std::printf("%s\n", f.c_str());
  return kExitOk;
}

}  // namespace fvpm
