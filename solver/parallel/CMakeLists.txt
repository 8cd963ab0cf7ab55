# The distributed pieces of a run (docs/parallel.md): decomposition, migration, halo exchange and
# the message layer. Depends on solver/ headers only (types, domain, particles), so that the solver
# can link it. The MPI communicator is compiled with FVPM_MPI only; the rest always.
add_library(fvpm_parallel
  communicator.cpp
  bisection.cpp
  load_balance.cpp
  migration.cpp
  halo.cpp
  rank_limits.cpp
  domain_decomposition.cpp
)
target_include_directories(fvpm_parallel PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(fvpm_parallel PUBLIC Eigen3::Eigen PRIVATE fvpm_warnings fmt::fmt)
if(FVPM_MPI)
  target_sources(fvpm_parallel PRIVATE mpi_communicator.cpp)
  target_link_libraries(fvpm_parallel PUBLIC MPI::MPI_CXX)
  target_compile_definitions(fvpm_parallel PUBLIC FVPM_MPI=1)
else()
  target_compile_definitions(fvpm_parallel PUBLIC FVPM_MPI=0)
endif()
