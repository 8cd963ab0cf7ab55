#include "app/memory_estimate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <vector>

namespace fvpm {

double bytes_per_particle(double h_over_dx) {
  return kBytesPerParticleFixed + kBytesPerParticlePerHOverDx2 * h_over_dx * h_over_dx;
}

double estimated_run_bytes(double particles, double h_over_dx) {
  return kRunBaseBytes + bytes_per_particle(h_over_dx) * particles;
}

double particle_bound(const Domain& domain, double dx) {
  if (!(dx > 0.0)) return std::numeric_limits<double>::infinity();
  double extent[2] = {0.0, 0.0};
  for (int d = 0; d < 2; ++d) {
    if (domain.periodic[d]) {
      extent[d] = domain.period(d);
      continue;
    }
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& s : domain.segments) {
      lo = std::min({lo, s.a[d], s.b[d]});
      hi = std::max({hi, s.a[d], s.b[d]});
    }
    extent[d] = hi > lo ? hi - lo : 0.0;
  }
  // One extra row and column: lattices may place particles on both edges.
  return (extent[0] / dx + 1.0) * (extent[1] / dx + 1.0);
}

namespace {

// A value in kB from /proc/meminfo ("MemAvailable:  123456 kB"), or -1.
double meminfo_bytes(const std::string& key) {
  std::ifstream in("/proc/meminfo");
  std::string name, unit;
  double value = 0.0;
  while (in >> name >> value) {
    std::getline(in, unit);
    if (name == key + ":") return value * 1024.0;
  }
  return -1.0;
}

// A cgroup memory limit file in bytes, or -1 ("max", no limit, missing or unreadable). cgroup v1
// writes "no limit" as a number near 2^63.
double cgroup_file_bytes(const std::string& path) {
  std::ifstream in(path);
  std::string text;
  if (!(in >> text) || text == "max") return -1.0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  return end != text.c_str() && *end == '\0' && v > 0 && v < 0x1p62 ? v : -1.0;
}

// The tightest cgroup memory limit that is set: cgroup v2 memory.max, v1 memory.limit_in_bytes,
// each at the root of the (container's) hierarchy and for this process's own group as listed in
// /proc/self/cgroup ("0::/PATH" for v2, "N:memory:/PATH" for v1). bytes < 0 if none is set.
AvailableMemory cgroup_limit() {
  std::vector<std::string> files{"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"};
  std::ifstream in("/proc/self/cgroup");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("0::/", 0) == 0 && line.size() > 4) files.push_back("/sys/fs/cgroup" + line.substr(3) + "/memory.max");
    const std::size_t v1 = line.find(":memory:/");
    if (v1 != std::string::npos && line.size() > v1 + 9)
      files.push_back("/sys/fs/cgroup/memory" + line.substr(v1 + 8) + "/memory.limit_in_bytes");
  }
  AvailableMemory best{-1.0, ""};
  for (const std::string& f : files)
    if (const double b = cgroup_file_bytes(f); b > 0 && (best.bytes < 0 || b < best.bytes))
      best = {b, "the cgroup limit " + f};
  return best;
}

}  // namespace

AvailableMemory available_memory() {
  if (const char* env = std::getenv("FVPM_MEMORY_AVAILABLE"); env != nullptr) {
    char* end = nullptr;
    const double v = std::strtod(env, &end);
    if (end == env || *end != '\0' || !std::isfinite(v) || v <= 0)
      throw std::invalid_argument(std::string("'") + env + "' is not a positive number of bytes");
    return {v, "FVPM_MEMORY_AVAILABLE"};
  }
  AvailableMemory m{std::numeric_limits<double>::infinity(), "unknown"};
  if (const double a = meminfo_bytes("MemAvailable"); a > 0) m = {a, "MemAvailable in /proc/meminfo"};
  if (const AvailableMemory c = cgroup_limit(); c.bytes > 0 && c.bytes < m.bytes) m = c;
  return m;
}

std::string format_bytes(double bytes) {
  char b[64];
  if (!std::isfinite(bytes)) return "unlimited";
  if (bytes >= 1e9) std::snprintf(b, sizeof b, "%.3g GB", bytes / 1e9);
  else if (bytes >= 1e6) std::snprintf(b, sizeof b, "%.3g MB", bytes / 1e6);
  else std::snprintf(b, sizeof b, "%.3g kB", bytes / 1e3);
  return b;
}

}  // namespace fvpm
