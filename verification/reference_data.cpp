#include "verification/reference_data.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numeric>
#include <sstream>

namespace fvpm {

const std::vector<double>& CsvTable::column(const std::string& name) const {
  const auto it = data.find(name);
  if (it == data.end()) throw std::runtime_error(source + ": no column '" + name + "'");
  return it->second;
}

CsvTable read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open file");
  CsvTable t;
  t.source = path;
  std::string line;
  if (!std::getline(in, line) || line.empty()) throw std::runtime_error(path + ": empty file (no header)");
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) {
      c.erase(0, c.find_first_not_of(" \t\r"));
      c.erase(c.find_last_not_of(" \t\r") + 1);
      if (c.empty()) throw std::runtime_error(path + ": line 1: empty column name");
      t.columns.push_back(c);
      t.data[c];
    }
  }
  int ln = 1;
  while (std::getline(in, line)) {
    ++ln;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::stringstream ss(line);
    std::string f;
    std::size_t k = 0;
    while (std::getline(ss, f, ',')) {
      if (k >= t.columns.size())
        throw std::runtime_error(path + ": line " + std::to_string(ln) + ": more fields than columns");
      char* end = nullptr;
      const double v = std::strtod(f.c_str(), &end);
      while (end && (*end == ' ' || *end == '\t' || *end == '\r')) ++end;
      if (end == f.c_str() || (end && *end != '\0'))
        throw std::runtime_error(path + ": line " + std::to_string(ln) + ": '" + f + "' is not a number");
      t.data[t.columns[k++]].push_back(v);
    }
    if (k != t.columns.size())
      throw std::runtime_error(path + ": line " + std::to_string(ln) + ": " + std::to_string(k) + " fields, expected " +
                               std::to_string(t.columns.size()));
  }
  return t;
}

std::string reference_dir() {
  if (const char* e = std::getenv("FVPM_REFERENCE_DIR")) return e;
  return FVPM_REFERENCE_DIR;
}

ProfileComparison compare_profile(const std::vector<double>& coord, const std::vector<double>& value,
                                  const std::vector<double>& rc, const std::vector<double>& rv, double lo, double hi) {
  std::vector<std::size_t> ord(coord.size());
  std::iota(ord.begin(), ord.end(), 0);
  std::sort(ord.begin(), ord.end(), [&](auto a, auto b) { return coord[a] < coord[b]; });
  std::vector<double> c, v;
  for (auto k : ord) {
    c.push_back(coord[k]);
    v.push_back(value[k]);
  }
  ProfileComparison r;
  double s2 = 0;
  for (std::size_t k = 0; k < rc.size(); ++k) {
    const double x = rc[k];
    if (x <= lo || x >= hi || c.empty() || x < c.front() || x > c.back()) continue;
    const auto it = std::lower_bound(c.begin(), c.end(), x);
    const std::size_t j = std::min<std::size_t>(std::max<std::ptrdiff_t>(it - c.begin(), 1), c.size() - 1);
    const double w = c[j] == c[j - 1] ? 0.0 : (x - c[j - 1]) / (c[j] - c[j - 1]);
    const double sim = (1 - w) * v[j - 1] + w * v[j];
    const double e = std::abs(sim - rv[k]);
    s2 += e * e;
    r.max = std::max(r.max, e);
    ++r.points;
  }
  r.rms = r.points ? std::sqrt(s2 / r.points) : NAN;
  return r;
}

bool ghia_profile(const std::string& line, const std::string& tag, std::vector<double>& coord,
                  std::vector<double>& value) {
  if (tag.rfind("ghia1982_Re", 0) != 0) return false;
  const std::string re = tag.substr(11);
  if (line == "u_vertical") {
    const CsvTable t = read_csv(reference_dir() + "/ghia1982_u_vertical_centreline_x0.5.csv");
    coord = t.column("y");
    value = t.column("u_Re" + re);
    return true;
  }
  if (line == "v_horizontal") {
    const CsvTable t = read_csv(reference_dir() + "/ghia1982_v_horizontal_centreline_y0.5.csv");
    coord = t.column("x");
    value = t.column("v_Re" + re);
    return true;
  }
  return false;
}

bool botella_profile(const std::string& line, std::vector<double>& coord, std::vector<double>& value) {
  if (line == "u_vertical") {
    const CsvTable t = read_csv(reference_dir() + "/botella_peyret1998_Re1000_vertical_centreline_x0.5.csv");
    coord = t.column("y");
    value = t.column("u");
    return true;
  }
  if (line == "v_horizontal") {
    const CsvTable t = read_csv(reference_dir() + "/botella_peyret1998_Re1000_horizontal_centreline_y0.5.csv");
    coord = t.column("x");
    value = t.column("v");
    return true;
  }
  return false;
}

}  // namespace fvpm
