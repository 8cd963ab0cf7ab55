// The per-particle arrays of ParticleState (solver/particles.hpp) that travel with a particle when
// it migrates to another rank: every member, listed once here so that none can be forgotten
// (verification/tests/test_parallel_fields.cpp fails if ParticleState gains a member that is not
// in the list). The particle id (Solver::ids()) travels beside them. Everything else per particle
// (primitives, geometry, the transport velocity, surface flags) is recomputed from these at every
// stage and is never migrated.
#pragma once

#include <array>

#include "solver/particles.hpp"

namespace fvpm::parallel {

struct StateField {
  const char* name;
  Points ParticleState::* points = nullptr;   // a kDim x N field, or
  Scalars ParticleState::* scalars = nullptr; // a field of N scalars
  int rows() const { return points ? kDim : 1; }
  double* data(ParticleState& s) const { return points ? (s.*points).data() : (s.*scalars).data(); }
  const double* data(const ParticleState& s) const { return points ? (s.*points).data() : (s.*scalars).data(); }
  void resize(ParticleState& s, int n) const {
    if (points) (s.*points).resize(kDim, n);
    else (s.*scalars).resize(n);
  }
};

inline constexpr std::array<StateField, 4> kStateFields{{
    {"x", &ParticleState::x, nullptr},
    {"mass", nullptr, &ParticleState::mass},
    {"momentum", &ParticleState::momentum, nullptr},
    {"volume", nullptr, &ParticleState::volume},
}};

// Doubles per particle over all fields.
inline constexpr int state_doubles() {
  int n = 0;
  for (const StateField& f : kStateFields) n += f.points ? kDim : 1;
  return n;
}

}  // namespace fvpm::parallel
