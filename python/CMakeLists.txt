# The `fvpm` Python module (pybind11), importable from the build tree:
#   PYTHONPATH=build/python /usr/bin/python3 -c "import fvpm"
# Debian's interpreter is the one with numpy/h5py/pytest; force it before pybind11 looks for Python
# (a pyenv `python3` earlier on PATH would otherwise be picked up).
set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter for the fvpm module" FORCE)
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter for the fvpm module" FORCE)
find_package(pybind11 CONFIG REQUIRED)

# NO_EXTRAS: no LTO (the solver libraries are not LTO objects) and no stripping.
pybind11_add_module(fvpm_python NO_EXTRAS fvpm_module.cpp)
target_link_libraries(fvpm_python PRIVATE fvpm_app fvpm_warnings)
set_target_properties(fvpm_python PROPERTIES
  OUTPUT_NAME fvpm
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)

if(FVPM_BUILD_TESTS)
  add_test(NAME python_module
           COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_module PROPERTIES
    LABELS python TIMEOUT ${FVPM_TIMEOUT_python}
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;${FVPM_TEST_ENVIRONMENT}")
endif()

# Install: the extension where /usr/bin/python3 finds it for the install prefix (FVPM_PYTHON_INSTALL_DIR,
# relative to the prefix). Empty (the default): chosen when installing, since `cmake --install --prefix P`
# and CPack (prefix /usr, cmake/packaging.cmake) set the prefix after configuration: Debian's
# lib/python3/dist-packages for the prefix /usr, lib/python3.X/dist-packages for any other (on
# sys.path for /usr/local, PYTHONPATH otherwise). The extension finds PREFIX/share/fvpm-lab from
# there (solver/data_dir.hpp). Integrator: for the package fvpm/ (_core*.so + Python files), put the
# extension in "\${fvpm_python_dir}/fvpm" and add
#   list(TRANSFORM FVPM_PYTHON_PACKAGE_FILES PREPEND fvpm/ OUTPUT_VARIABLE fvpm_package_files)
#   install(FILES ${fvpm_package_files} DESTINATION "\${fvpm_python_dir}/fvpm")
# (and the same two with ${FVPM_PYTHON_INSTALL_DIR}/fvpm in the branch above).
set(FVPM_PYTHON_INSTALL_DIR "" CACHE STRING
    "Python module install folder relative to the prefix (empty: lib/python3/dist-packages for /usr, else lib/python3.X/dist-packages)")
if(FVPM_PYTHON_INSTALL_DIR)
  install(TARGETS fvpm_python LIBRARY DESTINATION ${FVPM_PYTHON_INSTALL_DIR})
else()
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import sys; print(f'{sys.version_info[0]}.{sys.version_info[1]}')"
                  OUTPUT_VARIABLE fvpm_python_version OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
  install(CODE "cmake_path(NORMAL_PATH CMAKE_INSTALL_PREFIX OUTPUT_VARIABLE fvpm_prefix)
  if(fvpm_prefix MATCHES \"^/usr/?$\")
    set(fvpm_python_dir lib/python3/dist-packages)
  else()
    set(fvpm_python_dir lib/python${fvpm_python_version}/dist-packages)
  endif()")
  install(TARGETS fvpm_python LIBRARY DESTINATION "\${fvpm_python_dir}")
endif()
