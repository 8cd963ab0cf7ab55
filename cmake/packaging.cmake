# The Debian package: `cpack -G DEB` in the build tree writes fvpm-lab_<version>_amd64.deb
# (prefix /usr: /usr/bin/fvpm, the Python module in /usr/lib/python3/dist-packages, /usr/share/fvpm-lab).
set(CPACK_PACKAGE_NAME fvpm-lab)
set(CPACK_PACKAGE_VENDOR "fvpm-lab")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "2-D finite volume particle method solver with particle transport velocity corrections")
set(CPACK_PACKAGE_DESCRIPTION
    "fvpm runs, resumes and compares 2-D FVPM simulations (case files in TOML, runs in HDF5, studies\n with reports); a Python module `fvpm` and plot scripts; shipped cases, studies and reference data\n in /usr/share/fvpm-lab.")
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
# Stage with DESTDIR and the prefix /usr itself, so install rules that depend on the prefix (the
# Python module's folder, python/CMakeLists.txt) see /usr as in a real install.
set(CPACK_SET_DESTDIR ON)
set(CPACK_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # fvpm-lab_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "fvpm-lab developers <fvpm-lab@localhost>")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# Shared libraries (HDF5, GSL, libgomp, fmt, libstdc++ ...) by dpkg-shlibdeps when it is there
# (Debian packages dpkg-dev and file, which CPack uses to find the ELF files); the interpreter and
# modules the Python module and scripts import.
find_program(FVPM_DPKG_SHLIBDEPS dpkg-shlibdeps)
find_program(FVPM_FILE_COMMAND file)
if(FVPM_DPKG_SHLIBDEPS AND FVPM_FILE_COMMAND)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
else()
  message(WARNING "dpkg-shlibdeps or file not found (Debian packages dpkg-dev, file): "
                  "the .deb will not list its shared libraries")
endif()
set(fvpm_python3 "python3")
if(TARGET fvpm_python)  # (not in a sanitized build, which has no Python module)
  # The extension is built for one interpreter version (its ABI tag, e.g. cpython-311): 3.X only.
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import sys; print(sys.version_info[1])"
                  OUTPUT_VARIABLE fvpm_minor OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
  math(EXPR fvpm_next_minor "${fvpm_minor} + 1")
  set(fvpm_python3 "python3 (>= 3.${fvpm_minor}~), python3 (<< 3.${fvpm_next_minor})")
endif()
set(CPACK_DEBIAN_PACKAGE_DEPENDS "${fvpm_python3}, python3-numpy, python3-h5py")
# study_figures.py, plot_dam_break.py and animate_run.py draw with matplotlib (animate_run.py writes
# GIFs through Pillow, MP4 through ffmpeg); `fvpm study` notes a failed figure script in its report and
# still checks and reports, so recommendations, not dependencies.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3-matplotlib, python3-pil")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "ffmpeg")
# cpack packages what is built (build first: `cmake --build build`), like `cmake --install`: without
# this, its `preinstall` step builds every target, test suites included (minutes on 2 cores).
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)
include(CPack)
