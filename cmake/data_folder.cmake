# The data folder share/fvpm-lab (found at run time by solver/data_dir.hpp), the same layout in the
# build tree (build/share/fvpm-lab, links into the source tree, so edits need no reconfigure) and in
# an install (PREFIX/share/fvpm-lab, copies):
#   cases/*.toml                  the shipped case files
#   reference/                    reference tables (verification/reference/)
#   tolerances.toml               tolerance bands (verification/tolerances.toml)
#   scripts/                      the user scripts (FVPM_USER_SCRIPTS)
#   study_figures.py              -> scripts/study_figures.py (run by `fvpm study`)
#   verification/studies/*.toml   the shipped studies
#   verification/reference        -> ../reference        } so that the studies' relative paths
#   verification/tolerances.toml  -> ../tolerances.toml  } (../../cases/, ../reference/,
#                                                          ../tolerances.toml) resolve as in the source tree
set(FVPM_DATA_SUBDIR share/fvpm-lab)
set(FVPM_DATA_BUILD_DIR ${CMAKE_BINARY_DIR}/${FVPM_DATA_SUBDIR})
# Scripts for users (installed); the developer scripts (install_deps.sh, setup.sh, test.sh, ...) are not.
set(FVPM_USER_SCRIPTS scripts/plot_dam_break.py scripts/study_figures.py scripts/animate_run.py
    scripts/find_fvpm.py)

# A source file or folder at NAME in the data folder: a link in the build tree, a copy when installed
# (executable with a third argument PROGRAM).
function(fvpm_data_entry name source)
  get_filename_component(parent ${FVPM_DATA_BUILD_DIR}/${name} DIRECTORY)
  file(MAKE_DIRECTORY ${parent})
  file(CREATE_LINK ${CMAKE_SOURCE_DIR}/${source} ${FVPM_DATA_BUILD_DIR}/${name} SYMBOLIC)
  get_filename_component(dest ${FVPM_DATA_SUBDIR}/${name} DIRECTORY)
  if(IS_DIRECTORY ${CMAKE_SOURCE_DIR}/${source})
    install(DIRECTORY ${source}/ DESTINATION ${FVPM_DATA_SUBDIR}/${name})
  else()
    get_filename_component(file_name ${name} NAME)
    set(kind FILES)
    if("${ARGN}" STREQUAL "PROGRAM")
      set(kind PROGRAMS)
    endif()
    install(${kind} ${source} DESTINATION ${dest} RENAME ${file_name})
  endif()
endfunction()

# A relative link NAME -> TARGET inside the data folder, in the build tree and in the install.
function(fvpm_data_link name target)
  get_filename_component(parent ${FVPM_DATA_BUILD_DIR}/${name} DIRECTORY)
  file(MAKE_DIRECTORY ${parent})
  file(CREATE_LINK ${target} ${FVPM_DATA_BUILD_DIR}/${name} SYMBOLIC)
  # $ENV{DESTDIR}: CPack and `DESTDIR=... cmake --install` stage the install there.
  install(CODE "set(link \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${FVPM_DATA_SUBDIR}/${name}\")
    get_filename_component(parent \"\${link}\" DIRECTORY)
    file(MAKE_DIRECTORY \"\${parent}\")
    message(STATUS \"Installing: \${link} -> ${target}\")
    file(CREATE_LINK ${target} \"\${link}\" SYMBOLIC)")
endfunction()

# Case files and studies one link each; CONFIGURE_DEPENDS picks up added files at the next build.
file(GLOB fvpm_case_files CONFIGURE_DEPENDS RELATIVE ${CMAKE_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/cases/*.toml)
file(GLOB fvpm_study_files CONFIGURE_DEPENDS RELATIVE ${CMAKE_SOURCE_DIR}
     ${CMAKE_SOURCE_DIR}/verification/studies/*.toml)
foreach(file ${fvpm_case_files} ${fvpm_study_files})
  fvpm_data_entry(${file} ${file})
endforeach()
foreach(file ${FVPM_USER_SCRIPTS})
  fvpm_data_entry(${file} ${file} PROGRAM)
endforeach()
fvpm_data_entry(reference verification/reference)
fvpm_data_entry(tolerances.toml verification/tolerances.toml)
fvpm_data_link(study_figures.py scripts/study_figures.py)
fvpm_data_link(verification/reference ../reference)
fvpm_data_link(verification/tolerances.toml ../tolerances.toml)
