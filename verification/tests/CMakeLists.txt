include(GoogleTest)

# Test limits (FVPM_TIMEOUT_<label>, FVPM_TEST_ENVIRONMENT): top-level CMakeLists.txt.
# fvpm_test(NAME LABEL source...) : one GoogleTest executable, each test case a ctest test.
function(fvpm_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE fvpm_core GTest::gtest GTest::gtest_main fvpm_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS ${label} TIMEOUT ${FVPM_TIMEOUT_${label}})
  set_property(GLOBAL APPEND PROPERTY FVPM_GTEST_TARGETS ${name})
endfunction()

fvpm_test(test_config unit test_config.cpp)
fvpm_test(test_input_limits unit test_input_limits.cpp)
fvpm_test(test_case_files unit test_case_files.cpp)
fvpm_test(test_hdf5_writer unit test_hdf5_writer.cpp)
fvpm_test(test_run_file unit test_run_file.cpp)
target_link_libraries(test_hdf5_writer PRIVATE hdf5::hdf5)
fvpm_test(test_free_stream unit test_free_stream.cpp)
# The flux evaluator against a pair-by-pair scalar reference, bit for bit (about 0.3 s).
fvpm_test(test_fluxes unit test_fluxes.cpp)
fvpm_test(test_taylor_green verification test_taylor_green.cpp)
fvpm_test(test_cli unit test_cli.cpp)
fvpm_test(test_thread_governor unit test_thread_governor.cpp)
target_link_libraries(test_cli PRIVATE hdf5::hdf5)
add_dependencies(test_cli fvpm)

# Studies (`fvpm study`): the study-file parser and tolerance bands (unit), the reduced shipped
# studies end to end through the executable (pytest, label verification), the full ones (long).
fvpm_test(test_study_spec unit test_study_spec.cpp)
target_link_libraries(test_study_spec PRIVATE fvpm_study)
add_dependencies(test_study_spec fvpm)

foreach(study taylor_green_convergence_reduced taylor_green_methods_reduced lid_driven_cavity_methods_reduced
              oscillating_tank_methods_reduced dam_break_reduced couette_convergence
              taylor_green_convergence_mach_scaled_reduced)
  add_test(NAME study_${study}
           COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_studies.py -k ${study})
  set_tests_properties(study_${study} PROPERTIES LABELS verification TIMEOUT 300
    ENVIRONMENT "${FVPM_TEST_ENVIRONMENT}")
endforeach()
add_test(NAME study_failed_run_is_a_row
         COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_studies.py
                 -k "failed_run or jobs")
set_tests_properties(study_failed_run_is_a_row PROPERTIES LABELS verification TIMEOUT 300
  ENVIRONMENT "${FVPM_TEST_ENVIRONMENT}")

foreach(study taylor_green_convergence taylor_green_methods lid_driven_cavity_methods oscillating_tank_methods
              dam_break dam_break_resolution lid_driven_cavity_methods_100 lid_driven_cavity_complex_methods lid_driven_cavity_steady
              lid_driven_cavity_complex_resolution lid_driven_cavity_complex_long
              taylor_green_convergence_mach_scaled lid_driven_cavity_re100_convergence)
  add_test(NAME study_${study}
           COMMAND $<TARGET_FILE:fvpm> study ${CMAKE_SOURCE_DIR}/verification/studies/${study}.toml
                   --out ${CMAKE_BINARY_DIR}/studies/${study} --jobs 2)
  set_tests_properties(study_${study} PROPERTIES LABELS long TIMEOUT ${FVPM_TIMEOUT_long}
    ENVIRONMENT "${FVPM_TEST_ENVIRONMENT}")
endforeach()

# The install: cmake --install into a moved temporary prefix, run from there with the source and build
# trees hidden, strings, cpack -G DEB (verification/tests/test_install.sh; README.md, "Install").
add_test(NAME install_tree
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR}
                 ${CMAKE_COMMAND} ${CMAKE_CPACK_COMMAND} $<TARGET_EXISTS:fvpm_python>)
set_tests_properties(install_tree PROPERTIES LABELS install TIMEOUT ${FVPM_TIMEOUT_install}
  ENVIRONMENT "${FVPM_TEST_ENVIRONMENT}")

# Fuzzed case and study files (issue 19 item 2): >= 300 + 100 seeded mutants through the executable,
# two at a time (PROCESSORS 2, so that ctest -j2 runs nothing beside it); about 1 min.
add_test(NAME fuzz_input_files
         COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_fuzz.py)
set_tests_properties(fuzz_input_files PROPERTIES LABELS unit TIMEOUT 600 PROCESSORS 2
  ENVIRONMENT "${FVPM_TEST_ENVIRONMENT}")

# Runs SIGKILLed at 24+ seeded random moments (many inside output writes): each file opens with h5py
# and resumes bit for bit (issue 19 item 4). About 20 s.
add_test(NAME kills COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_kills.py)
set_tests_properties(kills PROPERTIES LABELS unit TIMEOUT ${FVPM_TIMEOUT_unit} ENVIRONMENT "${FVPM_TEST_ENVIRONMENT}")

fvpm_test(test_geometry unit test_geometry.cpp)
fvpm_test(test_segment_grid unit test_segment_grid.cpp)
fvpm_test(test_neighbour_search unit test_neighbour_search.cpp)
fvpm_test(test_corrections unit test_corrections.cpp)
fvpm_test(test_pair_standoff unit test_pair_standoff.cpp)
fvpm_test(test_taylor_green_corrections verification test_taylor_green_corrections.cpp)
fvpm_test(test_walls verification test_walls.cpp)
fvpm_test(test_long long test_long.cpp)
fvpm_test(test_verification_tools unit test_verification_tools.cpp)
fvpm_test(test_free_surface verification test_free_surface.cpp)
fvpm_test(test_liquid_inventory unit test_liquid_inventory.cpp)
fvpm_test(test_sloshing_mode verification test_sloshing_mode.cpp)
fvpm_test(test_run_driver unit test_run_driver.cpp)
# The distributed step on one process (SerialCommunicator; docs/parallel.md), ~1 s.
fvpm_test(test_distributed_solver unit test_distributed_solver.cpp)
target_link_libraries(test_distributed_solver PRIVATE fvpm_parallel)
# The regression tier: short runs against verification/baselines/ at 1e-10 (regenerate with
# scripts/regenerate_baselines.sh after an intended change of the numerics).
fvpm_test(test_regression regression test_regression.cpp)

# Smoke (label smoke, default suite, about 2 s each): one very short, coarse run of every shipped
# case file (smoke_run.sh): t = 0, 0.001 and 0.002 in the case's time units, at the nx below (a
# case file not listed runs at its own nx).
set(fvpm_smoke_nx couette=8 dam_break=15 dam_break_koshizuka=10 hydrostatic_tank=10 lid_driven_cavity=20
    lid_driven_cavity_complex=50 oscillating_tank=10 taylor_green=20)
file(GLOB fvpm_case_files CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cases/*.toml)
foreach(case_file ${fvpm_case_files})
  get_filename_component(name ${case_file} NAME_WE)
  set(nx_override "")
  foreach(entry ${fvpm_smoke_nx})
    if(entry MATCHES "^${name}=([0-9]+)$")
      set(nx_override --set discretisation.nx=${CMAKE_MATCH_1})
    endif()
  endforeach()
  add_test(NAME smoke_${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/smoke_run.sh ${case_file} ${CMAKE_BINARY_DIR}/smoke/${name}.h5 3
                   ${nx_override} --set time.end=0.002 --set time.output_interval=0.001
                   --set time.series_interval=0.001)
  set_tests_properties(smoke_${name} PROPERTIES LABELS smoke TIMEOUT 120 ENVIRONMENT "${FVPM_TEST_ENVIRONMENT}")
endforeach()

# The environment of every GoogleTest case (FVPM_TEST_ENVIRONMENT: top-level CMakeLists.txt), set
# after discovery: gtest_discover_tests' PROPERTIES cannot carry more than one variable.
get_property(fvpm_gtest_targets GLOBAL PROPERTY FVPM_GTEST_TARGETS)
set(fvpm_gtest_environment "")
foreach(target ${fvpm_gtest_targets})
  string(APPEND fvpm_gtest_environment
         "if(DEFINED ${target}_TESTS)\n  set_tests_properties(\${${target}_TESTS} PROPERTIES ENVIRONMENT \"${FVPM_TEST_ENVIRONMENT}\")\nendif()\n")
endforeach()
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/gtest_environment.cmake CONTENT "${fvpm_gtest_environment}")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/gtest_environment.cmake)

# RUN.xdmf through VTK's XDMF readers (Debian python3-paraview) and one pvbatch frame under an
# Xvfb server the test starts itself (skipped with the reason when none can be started).
add_test(NAME xdmf_paraview
         COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider -rs ${CMAKE_CURRENT_SOURCE_DIR}/test_xdmf.py)
set_tests_properties(xdmf_paraview PROPERTIES LABELS python TIMEOUT ${FVPM_TIMEOUT_python}
  ENVIRONMENT "${FVPM_TEST_ENVIRONMENT}")

# The domain decomposition (solver/parallel, docs/parallel.md): its serial logic (label unit, about
# 1 s) and, with FVPM_MPI, the same layer on 2 and 3 MPI ranks (label mpi, in the default suite,
# about 2 s each; 3 ranks oversubscribe the 2 cores). They link fvpm_parallel alone.
add_executable(test_parallel test_parallel_bisection.cpp test_parallel_halo.cpp test_parallel_fields.cpp)
target_link_libraries(test_parallel PRIVATE fvpm_parallel GTest::gtest GTest::gtest_main fvpm_warnings)
gtest_discover_tests(test_parallel DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit TIMEOUT ${FVPM_TIMEOUT_unit}
                     ENVIRONMENT "OMP_NUM_THREADS=1")
if(FVPM_MPI)
  add_executable(test_mpi_decomposition test_mpi_decomposition.cpp)
  target_link_libraries(test_mpi_decomposition PRIVATE fvpm_parallel GTest::gtest fvpm_warnings)
  foreach(np 2 3)
    # --oversubscribe: more ranks than cores; OMPI_ALLOW_RUN_AS_ROOT*: CI containers run as root.
    add_test(NAME mpi_decomposition_np${np}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} --oversubscribe ${MPIEXEC_PREFLAGS}
                     $<TARGET_FILE:test_mpi_decomposition> ${MPIEXEC_POSTFLAGS})
    set_tests_properties(mpi_decomposition_np${np} PROPERTIES LABELS mpi TIMEOUT 60 PROCESSORS 2
      ENVIRONMENT "OMP_NUM_THREADS=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  endforeach()
  # The distributed solver against the serial one (Taylor-Green 50^2 oger, 30 steps, and a halo too
  # narrow; on 3 ranks, the uneven split; ~6 s, 11 s on a loaded machine) and `fvpm run` under
  # mpirun against the serial run file (~6 s; np2 also checks the refusals, ~9 s, 17 s loaded).
  add_executable(test_mpi_solver test_mpi_solver.cpp)
  target_link_libraries(test_mpi_solver PRIVATE fvpm_app fvpm_parallel GTest::gtest fvpm_warnings)
  add_test(NAME mpi_solver_np3
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 3 --oversubscribe ${MPIEXEC_PREFLAGS}
                   $<TARGET_FILE:test_mpi_solver> ${MPIEXEC_POSTFLAGS})
  set_tests_properties(mpi_solver_np3 PROPERTIES LABELS mpi TIMEOUT 60 PROCESSORS 2
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;${FVPM_TEST_ENVIRONMENT}")
  foreach(np 2 3)
    add_test(NAME mpi_run_np${np}
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_mpi_run.py ${np} ${MPIEXEC_EXECUTABLE} ${MPIEXEC_PREFLAGS})
    set_tests_properties(mpi_run_np${np} PROPERTIES LABELS mpi TIMEOUT 120 PROCESSORS 2
      ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;${FVPM_TEST_ENVIRONMENT}")
  endforeach()
  # The dam break on 3 ranks through the wall impact, against the serial run (labels mpi, long: ~40 s).
  add_test(NAME mpi_dam_break_impact_np3
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_mpi_impact.py ${MPIEXEC_EXECUTABLE} ${MPIEXEC_PREFLAGS})
  set_tests_properties(mpi_dam_break_impact_np3 PROPERTIES LABELS "mpi;long" TIMEOUT 600 PROCESSORS 2
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;${FVPM_TEST_ENVIRONMENT}")
  # `fvpm study --ranks 2` against the serial study, and its refusals (~3 s).
  add_test(NAME study_ranks_np2 COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_study_ranks.py)
  set_tests_properties(study_ranks_np2 PROPERTIES LABELS mpi TIMEOUT 120 PROCESSORS 2
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;${FVPM_TEST_ENVIRONMENT}")
  # `fvpm bench` on 2 ranks: the distributed figures and their sanity, --ranks, --halo 2 (~4 s).
  add_test(NAME mpi_bench_np2
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_mpi_bench.py ${MPIEXEC_EXECUTABLE} ${MPIEXEC_PREFLAGS})
  set_tests_properties(mpi_bench_np2 PROPERTIES LABELS mpi TIMEOUT 60 PROCESSORS 2
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;${FVPM_TEST_ENVIRONMENT}")
endif()
