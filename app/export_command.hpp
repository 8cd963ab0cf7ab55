// `fvpm export RUN.h5 [--out FILE.xdmf]`: writes the XDMF description of an existing run file
// (solver/xdmf_writer.hpp), e.g. for a file written before schema 4 (particles only, no walls).
#pragma once

#include <string>

namespace fvpm {

struct ExportCommand {
  std::string file;
  std::string out;  // default: RUN.xdmf beside RUN.h5
  bool quiet = false;
};

// Exit status: 0, 2 for a missing / non-fvpm run file or an impossible --out (nothing written), 1
// when the XDMF file cannot be written.
int export_command(const ExportCommand& cmd);

}  // namespace fvpm
