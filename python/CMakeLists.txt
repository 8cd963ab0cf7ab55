# The `fvpm` Python package (pybind11 extension fvpm._core + Python files), importable from the build tree:
#   PYTHONPATH=build/python /usr/bin/python3 -c "import fvpm"
# Debian's interpreter is the one with numpy/h5py/pytest; force it before pybind11 looks for Python
# (a pyenv `python3` earlier on PATH would otherwise be picked up).
set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter for the fvpm module" FORCE)
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter for the fvpm module" FORCE)
find_package(pybind11 CONFIG REQUIRED)

# The package build/python/fvpm/ (self-contained; README.md, "Python module"): the extension
# fvpm/_core.cpython-*.so built here, and the files of FVPM_PYTHON_PACKAGE_FILES linked from
# python/fvpm/ (symbolic links, so an edit of a .py or .pyi file needs no rebuild).
set(FVPM_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/fvpm)
set(FVPM_PYTHON_PACKAGE_FILES __init__.py _reader.py _core.pyi py.typed)

# NO_EXTRAS: no LTO (the solver libraries are not LTO objects) and no stripping.
pybind11_add_module(fvpm_python NO_EXTRAS fvpm_module.cpp)
target_link_libraries(fvpm_python PRIVATE fvpm_app fvpm_warnings)
set_target_properties(fvpm_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${FVPM_PYTHON_PACKAGE_DIR})

file(MAKE_DIRECTORY ${FVPM_PYTHON_PACKAGE_DIR})
foreach(f IN LISTS FVPM_PYTHON_PACKAGE_FILES)
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/fvpm/${f} ${FVPM_PYTHON_PACKAGE_DIR}/${f} SYMBOLIC)
endforeach()
# The single-file module of earlier builds would be shadowed by the package; remove it.
file(GLOB _fvpm_old_module ${CMAKE_BINARY_DIR}/python/fvpm.cpython-*.so)
if(_fvpm_old_module)
  file(REMOVE ${_fvpm_old_module})
endif()

if(FVPM_BUILD_TESTS)
  add_test(NAME python_module
           COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_module PROPERTIES
    LABELS python TIMEOUT ${FVPM_TIMEOUT_python}
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;${FVPM_TEST_ENVIRONMENT}")
endif()

# Install: the package fvpm/ (the extension _core*.so and the Python files of python/fvpm/, copied from
# the source tree, not the build tree's links) where /usr/bin/python3 finds it for the install prefix
# (FVPM_PYTHON_INSTALL_DIR, relative to the prefix). Empty (the default): chosen when installing, since
# `cmake --install --prefix P` and CPack (prefix /usr, cmake/packaging.cmake) set the prefix after
# configuration: Debian's lib/python3/dist-packages for the prefix /usr, lib/python3.X/dist-packages for
# any other (on sys.path for /usr/local, PYTHONPATH otherwise). The extension finds PREFIX/share/fvpm-lab
# from there (solver/data_dir.hpp, 4 folders up).
list(TRANSFORM FVPM_PYTHON_PACKAGE_FILES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/fvpm/ OUTPUT_VARIABLE fvpm_package_files)
set(FVPM_PYTHON_INSTALL_DIR "" CACHE STRING
    "Python module install folder relative to the prefix (empty: lib/python3/dist-packages for /usr, else lib/python3.X/dist-packages)")
if(FVPM_PYTHON_INSTALL_DIR)
  install(TARGETS fvpm_python LIBRARY DESTINATION ${FVPM_PYTHON_INSTALL_DIR}/fvpm)
  install(FILES ${fvpm_package_files} DESTINATION ${FVPM_PYTHON_INSTALL_DIR}/fvpm)
else()
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import sys; print(f'{sys.version_info[0]}.{sys.version_info[1]}')"
                  OUTPUT_VARIABLE fvpm_python_version OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
  install(CODE "cmake_path(NORMAL_PATH CMAKE_INSTALL_PREFIX OUTPUT_VARIABLE fvpm_prefix)
  if(fvpm_prefix MATCHES \"^/usr/?$\")
    set(fvpm_python_dir lib/python3/dist-packages)
  else()
    set(fvpm_python_dir lib/python${fvpm_python_version}/dist-packages)
  endif()")
  install(TARGETS fvpm_python LIBRARY DESTINATION "\${fvpm_python_dir}/fvpm")
  install(FILES ${fvpm_package_files} DESTINATION "\${fvpm_python_dir}/fvpm")
endif()
