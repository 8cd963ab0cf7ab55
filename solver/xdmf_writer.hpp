// The XDMF 2 description of a run file (README.md, "ParaView"): RUN.xdmf beside RUN.h5, light XML
// that points into the HDF5 file, so that ParaView (or any VTK XDMF reader) opens a run with no
// plugin. A Temporal collection has one entry per snapshot at its time in case time units (the
// snapshot's solver time / the root attribute time_scale); each entry is a Spatial collection of
// the grid "particles" (Polyvertex: one vertex cell per particle, XY geometry from `position`,
// every other per-particle dataset of the snapshot as a point attribute, scalar or 2-component
// vector, plus `support_radius` as a constant XDMF Function when the file has that attribute) and,
// where the file has /walls/NNNNNN with at least one segment, the grid "walls" (Polyline with two
// nodes per element, i.e. one line cell per wall segment, cell attribute `wall`).
//
// The HDF5 file is referred to by its path relative to the XDMF file's folder (the pair can be
// moved together). The XDMF file is replaced atomically: written to FILE.tmp, then renamed.
// The writer reads only shapes and attributes, and caches what it has described, so update()
// after every output reads only the new snapshots (a snapshot group no longer in the file, e.g.
// after `fvpm resume` dropped it, is forgotten).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace fvpm {

// RUN.h5 -> RUN.xdmf (the extension replaced; appended if there is none; RUN.xdmf -> RUN.xdmf.xdmf).
std::string xdmf_path_for(const std::string& h5_path);

class XdmfWriter {
 public:
  // xdmf_path empty: xdmf_path_for(h5_path).
  explicit XdmfWriter(std::string h5_path, std::string xdmf_path = "");

  // Rescans the run file and rewrites the XDMF file. Throws Hdf5Error for a file that cannot be
  // read and std::runtime_error (naming the file) when the XDMF file cannot be written.
  void update();

  const std::string& xdmf_path() const { return xdmf_path_; }
  std::size_t snapshots() const { return entries_.size(); }

 private:
  // One dataset referred to from the XML.
  struct Array {
    std::string name;  // dataset name in its group
    int rank = 1;
    std::size_t rows = 0, cols = 1;
    bool integer = false;
    std::size_t bytes = 8;
  };
  struct Entry {
    double time = 0.0;  // solver time
    std::size_t particles = 0;
    std::vector<Array> fields;  // position first
    bool walls = false;
    Array points, lines, wall;
  };

  std::string xml() const;

  std::string h5_path_, xdmf_path_, h5_reference_;
  double time_scale_ = 1.0;
  double support_radius_ = 0.0;  // 0: none in the file
  std::map<int, Entry> entries_;
};

}  // namespace fvpm
