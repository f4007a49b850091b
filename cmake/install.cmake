# What `cmake --install` puts where, and the Debian package CPack makes of it
# (`cpack -G DEB` in the build directory; tests/package_test.sh checks it).
#
#   bin/chute                          the command-line program
#   sbin/chuted                        the daemon (a system service: sbin)
#   lib/systemd/system/chuted.service  deploy/chuted.service, paths for this prefix
#   share/chute/chuted.flags           deploy/chuted.flags, the example
#                                      configuration, to copy to
#                                      SYSCONFDIR/chuted/chuted.flags
#   share/chute/examples/              job specs ready to run
#   share/doc/chute/                   README.md, LICENSE, CITATION.cff, docs/
#   CHUTE_PYTHON_INSTALL_DIR/chute/    the Python package (see below)
include(GNUInstallDirs)

install(TARGETS chute RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS chuted RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})

# The unit as deploy/chuted.service has it, with the daemon and its
# configuration where the prefix of the install puts them (a package built
# for /usr: /usr/sbin/chuted and /etc/chuted/chuted.flags). Written at
# install time: cpack installs under its own prefix, not the configured one.
install(CODE "set(chute_unit_source \"${PROJECT_SOURCE_DIR}/deploy/chuted.service\")
set(chute_sbindir \"${CMAKE_INSTALL_SBINDIR}\")")
install(CODE [[
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(chute_etc "/etc")
  else()
    set(chute_etc "${CMAKE_INSTALL_PREFIX}/etc")
  endif()
  file(READ "${chute_unit_source}" chute_unit)
  string(REPLACE "/usr/local/bin/chuted" "${CMAKE_INSTALL_PREFIX}/${chute_sbindir}/chuted" chute_unit "${chute_unit}")
  string(REPLACE "/etc/chuted/" "${chute_etc}/chuted/" chute_unit "${chute_unit}")
  set(chute_unit_path "$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}/lib/systemd/system/chuted.service")
  message(STATUS "Installing: ${chute_unit_path}")
  file(WRITE "${chute_unit_path}" "${chute_unit}")
]])
install(FILES ${PROJECT_SOURCE_DIR}/deploy/chuted.flags DESTINATION ${CMAKE_INSTALL_DATADIR}/chute)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/chute/examples)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/LICENSE ${PROJECT_SOURCE_DIR}/CITATION.cff
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})

# The Python package chute is installed by python/CMakeLists.txt, which
# owns where it goes (CHUTE_PYTHON_INSTALL_DIR).

# The Debian package: its dependencies are found by dpkg-shlibdeps (from
# dpkg-dev) from the libraries the binaries link.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME chute)
set(CPACK_PACKAGE_VENDOR "The chute authors")
set(CPACK_PACKAGE_CONTACT "The chute authors <chute@invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "discrete-element simulation of dense granular chute flow")
set(CPACK_PACKAGE_DESCRIPTION
    "chute simulates dense granular flow down a rough inclined plane by the discrete-element
 method (after Silbert, Grest, Brewster and Levine, Phys. Rev. Lett. 99, 068002, 2007)
 and measures contact lifetimes, depth profiles and the rheology. The daemon chuted
 runs a research group's jobs; chute runs them locally or on the daemon.")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
# Installing and packaging take what the build made and build nothing: the
# package test runs cpack while other tests run the binaries, and a rebuild
# there (sources newer than the build) relinked them under those tests.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY TRUE)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# The service user comes from the postinst (adduser); results.h5 is read
# with h5py or the HDF5 tools; the web view serves Debian's Chart.js.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser, libjs-chart.js")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3-h5py, hdf5-tools")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${PROJECT_SOURCE_DIR}/deploy/debian/postinst)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
