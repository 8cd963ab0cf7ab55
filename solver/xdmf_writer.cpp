#include "solver/xdmf_writer.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "solver/hdf5_file.hpp"
#include "solver/run_file_schema.hpp"

namespace fvpm {

namespace fs = std::filesystem;

namespace {

std::string escaped(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// The HDF5 file as the XDMF file refers to it: relative to the XDMF file's folder.
std::string reference_to(const std::string& h5_path, const std::string& xdmf_path) {
  const fs::path h5 = fs::absolute(h5_path).lexically_normal();
  const fs::path rel = h5.lexically_relative(fs::absolute(xdmf_path).lexically_normal().parent_path());
  return rel.empty() ? h5.generic_string() : rel.generic_string();
}

}  // namespace

std::string xdmf_path_for(const std::string& h5_path) {
  fs::path p(h5_path);
  if (p.extension() == ".xdmf") return h5_path + ".xdmf";  // never the run file itself (--out RUN.xdmf)
  return p.replace_extension(".xdmf").string();
}

XdmfWriter::XdmfWriter(std::string h5_path, std::string xdmf_path)
    : h5_path_(std::move(h5_path)),
      xdmf_path_(xdmf_path.empty() ? xdmf_path_for(h5_path_) : std::move(xdmf_path)),
      h5_reference_(reference_to(h5_path_, xdmf_path_)) {}

void XdmfWriter::update() {
  Hdf5File f = Hdf5File::open(h5_path_, Hdf5File::Access::read);
  auto array_of = [&f](const std::string& group, const std::string& name) {
    const Hdf5Shape s = f.shape(group + "/" + name);
    Array a;
    a.name = name;
    a.rank = s.rank;
    a.rows = s.rows;
    a.cols = s.cols;
    a.integer = s.integer;
    a.bytes = s.bytes;
    return a;
  };
  const Hdf5Attributes root = f.attributes("/");
  if (const auto it = root.numbers.find("time_scale"); it != root.numbers.end() && it->second > 0)
    time_scale_ = it->second;
  if (const auto it = root.numbers.find("support_radius"); it != root.numbers.end()) support_radius_ = it->second;

  std::set<int> present;
  for (const std::string& name : f.links(std::string(kSnapshotsGroup))) {
    const int index = output_index(name);
    if (index < 0) continue;
    present.insert(index);
    if (entries_.count(index)) continue;
    const std::string group = output_group(kSnapshotsGroup, index);
    const Hdf5Attributes attrs = f.attributes(group);
    const auto time = attrs.numbers.find("time");
    if (time == attrs.numbers.end() || !f.exists(group + "/position")) continue;  // not a snapshot this writer knows
    Entry e;
    e.time = time->second;
    const Array position = array_of(group, "position");
    if (position.rank != 2 || position.cols != 2 || position.integer)
      f.fail(group + "/position", "is not an (N, 2) array of reals");
    e.particles = position.rows;
    e.fields.push_back(position);
    for (const std::string& field : f.links(group)) {
      if (field == "position" || !f.is_dataset(group + "/" + field)) continue;
      const Array a = array_of(group, field);
      if (a.rows == e.particles && ((a.rank == 1) || a.cols == 2)) e.fields.push_back(a);
    }
    const std::string walls = output_group(kWallsGroup, index);
    if (f.exists(walls + "/points") && f.exists(walls + "/lines") && f.exists(walls + "/wall")) {
      e.points = array_of(walls, "points");
      e.lines = array_of(walls, "lines");
      e.wall = array_of(walls, "wall");
      e.walls = e.lines.rows > 0 && e.points.rank == 2 && e.points.cols == 2 && e.lines.rank == 2 &&
                e.lines.cols == 2 && e.lines.integer && e.wall.rows == e.lines.rows;
    }
    entries_[index] = std::move(e);
  }
  f.close();
  for (auto it = entries_.begin(); it != entries_.end();)
    it = present.count(it->first) ? std::next(it) : entries_.erase(it);

  const std::string tmp = xdmf_path_ + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << xml();
    out.close();
    if (!out) throw std::runtime_error(tmp + ": cannot write the XDMF file");
  }
  std::error_code ec;
  fs::rename(tmp, xdmf_path_, ec);
  if (ec) throw std::runtime_error(xdmf_path_ + ": cannot replace the XDMF file (" + ec.message() + ")");
}

std::string XdmfWriter::xml() const {
  std::ostringstream x;
  const std::string file = escaped(h5_reference_);
  auto item = [&](const std::string& group, const Array& a, const std::string& indent) {
    x << indent << "<DataItem Dimensions=\"" << a.rows;
    if (a.rank == 2) x << " " << a.cols;
    x << "\" NumberType=\"" << (a.integer ? "Int" : "Float") << "\" Precision=\"" << a.bytes << "\" Format=\"HDF\">"
      << file << ":" << group << "/" << escaped(a.name) << "</DataItem>\n";
  };
  x << "<?xml version=\"1.0\" ?>\n"
    << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<Xdmf Version=\"2.0\">\n"
    << " <Domain>\n"
    << "  <Grid Name=\"run\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& [index, e] : entries_) {
    const std::string group = output_group(kSnapshotsGroup, index);
    x << "   <Grid Name=\"snapshot_" << group.substr(group.size() - 6)
      << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "    <Time Value=\"" << number(e.time / time_scale_) << "\"/>\n"
      << "    <Grid Name=\"particles\" GridType=\"Uniform\">\n"
      << "     <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << e.particles
      << "\" NodesPerElement=\"1\"/>\n"
      << "     <Geometry GeometryType=\"XY\">\n";
    item(group, e.fields.front(), "      ");
    x << "     </Geometry>\n";
    const Array* scalar = nullptr;
    for (std::size_t k = 1; k < e.fields.size(); ++k) {
      const Array& a = e.fields[k];
      if (a.rank == 1 && !a.integer && scalar == nullptr) scalar = &a;
      x << "     <Attribute Name=\"" << escaped(a.name) << "\" AttributeType=\"" << (a.rank == 1 ? "Scalar" : "Vector")
        << "\" Center=\"Node\">\n";
      item(group, a, "      ");
      x << "     </Attribute>\n";
    }
    // A constant point array without N stored copies: 0 * (a scalar field) + R, evaluated by the
    // reader (the XDMF 2 reader does; the Xdmf3 readers skip it with a message).
    if (support_radius_ > 0 && scalar != nullptr) {
      x << "     <Attribute Name=\"support_radius\" AttributeType=\"Scalar\" Center=\"Node\">\n"
        << "      <DataItem ItemType=\"Function\" Function=\"0 * $0 + " << number(support_radius_) << "\" Dimensions=\""
        << e.particles << "\" NumberType=\"Float\" Precision=\"8\">\n";
      item(group, *scalar, "       ");
      x << "      </DataItem>\n"
        << "     </Attribute>\n";
    }
    x << "    </Grid>\n";
    if (e.walls) {
      const std::string walls = output_group(kWallsGroup, index);
      x << "    <Grid Name=\"walls\" GridType=\"Uniform\">\n"
        << "     <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << e.lines.rows
        << "\" NodesPerElement=\"2\">\n";
      item(walls, e.lines, "      ");
      x << "     </Topology>\n"
        << "     <Geometry GeometryType=\"XY\">\n";
      item(walls, e.points, "      ");
      x << "     </Geometry>\n"
        << "     <Attribute Name=\"wall\" AttributeType=\"Scalar\" Center=\"Cell\">\n";
      item(walls, e.wall, "      ");
      x << "     </Attribute>\n"
        << "    </Grid>\n";
    }
    x << "   </Grid>\n";
  }
  x << "  </Grid>\n"
    << " </Domain>\n"
    << "</Xdmf>\n";
  return x.str();
}

}  // namespace fvpm
