#include "app/export_command.hpp"

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "app/run_file.hpp"
#include "app/simulation.hpp"
#include "solver/xdmf_writer.hpp"

namespace fvpm {

namespace {
int bad_input(const std::string& message) {
  std::cerr << "fvpm: error: " << message << "\n";
  return kExitBadInput;
}
}  // namespace

int export_command(const ExportCommand& cmd) {
  namespace fs = std::filesystem;
  try {
    read_run_file(cmd.file);  // refuses a missing, non-HDF5, damaged or foreign file by name
  } catch (const std::exception& e) {
    return bad_input(e.what());
  }
  const std::string out = cmd.out.empty() ? xdmf_path_for(cmd.file) : cmd.out;
  std::error_code ec;
  if (fs::equivalent(out, cmd.file, ec))
    return bad_input(out + ": --out is the run file itself; give an .xdmf file name");
  const fs::path folder = fs::absolute(out).parent_path();
  if (!fs::is_directory(folder)) return bad_input(out + ": --out: folder '" + folder.string() + "' does not exist");
  try {
    XdmfWriter writer(cmd.file, out);
    writer.update();
    if (!cmd.quiet)
      std::printf("fvpm: wrote %s (%zu snapshots of %s)\n", out.c_str(), writer.snapshots(), cmd.file.c_str());
  } catch (const std::exception& e) {
    std::cerr << "fvpm: error: " << e.what() << "\n";
    return kExitError;
  }
  return kExitOk;
}

}  // namespace fvpm
