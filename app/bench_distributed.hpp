// `fvpm bench` under mpirun (docs/parallel.md, "Scaling"): the Taylor-Green benchmark with the
// particles spread over the MPI ranks, and the decomposition's costs.
#pragma once

#include <string>
#include <vector>

namespace fvpm {

// Every rank builds the same Taylor-Green case per size, distributes it and steps it; rank 0
// prints the throughput (particle-steps/s of the whole job), the ghost fraction (ghosts / owned,
// mean and max over the ranks), the load imbalance (max owned / mean owned - 1) and the compute,
// halo exchange and rebuild (migration + halo lists) time per step, max and mean over the ranks.
// Exit 2 (rank 0's message) for a build without MPI or a rank count the subdomains cannot carry.
// halo: "auto" (fvpm run's choice for Taylor-Green, run_halo_mode()), "wide" or "3" (3 neighbour
// radii 2R + skin, the redundant kernels), "narrow" (2R + skin, the exchanged dependencies; both bit
// for bit), "2" (the wide path on 2 x 2R + skin: equal to the serial run to round-off only).
inline const std::vector<std::string> kBenchHalos = {"auto", "wide", "narrow", "3", "2"};
int bench_distributed(const std::vector<int>& sizes, int steps, const std::string& correction, const std::string& halo,
                      int ranks);

// `fvpm bench --ranks R` (R > 1) outside mpirun: replaces this process by `mpirun -np R` of this
// executable with the same bench options (the mpiexec CMake found, else `mpirun` on PATH), with
// OMP_NUM_THREADS=1 unless it is set (one thread per rank). Exit 2 for a build without MPI, 1 if
// mpirun cannot be started; otherwise mpirun's exit status.
int bench_under_mpirun(const std::vector<int>& sizes, int steps, const std::string& correction, const std::string& halo,
                       int ranks);

}  // namespace fvpm
