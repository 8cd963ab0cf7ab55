cmake_minimum_required(VERSION 3.25)
project(fvpm_lab VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(GSL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(GTest REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# MPI domain decomposition (solver/parallel, docs/parallel.md): on when OpenMPI's C API is found.
find_package(MPI COMPONENTS CXX QUIET)
option(FVPM_MPI "Build the MPI pieces of the domain decomposition" ${MPI_CXX_FOUND})
if(FVPM_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "FVPM_MPI=ON but no MPI (C++) was found: install libopenmpi-dev (scripts/install_deps.sh)")
endif()

# AddressSanitizer + UndefinedBehaviorSanitizer for everything built here (the sanitizer tier of
# scripts/test.sh, build-asan/): the first report halts the process; no Python module.
option(FVPM_SANITIZE "Build with ASan and UBSan (-O1, halt on the first report)" OFF)
if(FVPM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -O1 -g1)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for our own targets only.
add_library(fvpm_warnings INTERFACE)
target_compile_options(fvpm_warnings INTERFACE -Wall -Wextra -Wpedantic)

# Version string baked into every output file.
execute_process(COMMAND git describe --always --dirty --tags
                WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE FVPM_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT FVPM_GIT_DESCRIBE)
  set(FVPM_GIT_DESCRIBE "unknown")
endif()

# The data folder share/fvpm-lab (solver/data_dir.hpp): cases, studies, reference data, scripts.
include(cmake/data_folder.cmake)

add_subdirectory(solver)
add_subdirectory(methods)
add_subdirectory(cases)
add_subdirectory(verification)
add_subdirectory(app)

# Everything except the executables, for tests and the Python module.
add_library(fvpm_core INTERFACE)
target_link_libraries(fvpm_core INTERFACE fvpm_app fvpm_cases fvpm_methods fvpm_verification fvpm_solver)

option(FVPM_BUILD_TESTS "Build the GoogleTest suites" ON)
# Every test has a TIMEOUT (seconds, by label: about 5x the slowest test of the label on one
# core) and runs with one OpenMP thread (the results do not depend on the thread count; ctest -j2
# then fills the two cores of the CI machine).
set(FVPM_TIMEOUT_unit 300)
set(FVPM_TIMEOUT_regression 300)
set(FVPM_TIMEOUT_verification 1500)
set(FVPM_TIMEOUT_python 900)
set(FVPM_TIMEOUT_install 600)
set(FVPM_TIMEOUT_long 21600)
# Tests get every path from this environment (nothing is compiled in): the data folder of the build
# tree, the source tree (case files, studies, baselines) and the executable.
set(FVPM_TEST_ENVIRONMENT "OMP_NUM_THREADS=1" "FVPM_DATA_DIR=${FVPM_DATA_BUILD_DIR}"
    "FVPM_SOURCE_DIR=${CMAKE_SOURCE_DIR}" "FVPM_BINARY=$<TARGET_FILE:fvpm>")

if(FVPM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(verification/tests)
endif()

option(FVPM_BUILD_PYTHON "Build the fvpm Python module (pybind11)" ON)
if(FVPM_BUILD_PYTHON AND NOT FVPM_SANITIZE)
  add_subdirectory(python)
endif()

# `cpack -G DEB` in the build tree: fvpm-lab_<version>_amd64.deb (README.md, "Install").
include(cmake/packaging.cmake)
