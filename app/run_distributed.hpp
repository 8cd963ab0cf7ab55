// `fvpm run` under mpirun (docs/parallel.md): the run's particles spread over the MPI ranks by
// the domain decomposition (solver/parallel), the same output file as the serial run, written by
// rank 0; `fvpm resume` of such a file on any rank count.
#pragma once

#include <string>

#include "app/run.hpp"
#include "solver/solver.hpp"

namespace fvpm {

// The size of the MPI job this process was started in (OpenMPI's OMPI_COMM_WORLD_SIZE, or the
// PMI_SIZE of other launchers); 1 outside mpirun. Read from the environment, so that a serial run
// never initialises MPI.
int launched_ranks();
// 0 on rank 0 (and outside mpirun), 1 on any other rank: who prints a refusal before MPI is initialised.
int launched_rank();

// `fvpm run` on `ranks` > 1 MPI ranks: every rank loads the case (the same replicated initial
// state) and checks it; a case this increment cannot distribute, or a rank count its subdomains
// cannot carry (the largest that fits is named), is refused with exit 2 by every rank (rank 0
// prints the message). Then rank 0 writes the run file and the progress, the others compute with
// it; a breakdown on any rank ends every rank with exit 3. A runtime error on one rank aborts the
// job (MPI_Abort, exit status 1).
int run_distributed(const RunCommand& cmd, int ranks);

// `fvpm resume RUN.h5` on `ranks` > 1 MPI ranks: every rank reads the last snapshot and restores
// the whole state, then the restored solver is distributed (whatever the rank count of the earlier
// parts: the layout depends only on the positions); rank 0 holds the lock and writes. Refusals
// (resume_command's, and a rank count check_ranks rejects) exit 2 on every rank with rank 0's message.
int resume_distributed(const ResumeCommand& cmd, int ranks);

// The halo `fvpm run` uses on several ranks (docs/parallel.md, "The halo choice"): the narrow one
// for a case without a free surface, the wide one for a free surface (the narrow halo does not
// classify free surfaces). $FVPM_HALO = wide or narrow overrides the default; narrow still falls
// back to wide for a free surface. halo_env_error(): why $FVPM_HALO is invalid ("" if it is not).
HaloMode run_halo_mode(const Solver& s);
std::string halo_env_error();
// Any other command under mpirun with more than one rank (export, study, bench): exit 2.
int refuse_under_mpirun(const std::string& command, int ranks);

}  // namespace fvpm
