// Migration of particles to the ranks that own their positions (at a Verlet rebuild).
#pragma once

#include <cstdint>
#include <vector>

#include "solver/parallel/bisection.hpp"
#include "solver/parallel/communicator.hpp"
#include "solver/particles.hpp"

namespace fvpm::parallel {

struct MigrationStats {
  long long sent = 0;      // particles this rank gave away
  long long received = 0;  // particles it got from other ranks
};

// Collective. Every owned particle whose position the decomposition assigns to another rank goes
// there with every field of kStateFields (particle_fields.hpp) and its id. Afterwards this rank
// owns exactly the particles in its subdomain, in ascending id order: a canonical layout that does
// not depend on the history, so that a run resumed on the same rank count lays out its particles
// as the uninterrupted one. Throws std::logic_error on a duplicate id, std::invalid_argument if
// the decomposition has another rank count than comm or ids another size than the state.
MigrationStats migrate(const Decomposition& decomposition, ParticleState& state, std::vector<std::int64_t>& ids,
                       Communicator& comm);

// The particles of a full state (every rank holds the same, e.g. the case's initial state) that
// `rank` owns, in ascending id order, without communication.
void keep_owned(const Decomposition& decomposition, int rank, ParticleState& state, std::vector<std::int64_t>& ids);

}  // namespace fvpm::parallel
