# Install and Debian package (CPack). `cmake --install build [--prefix P]` puts
#   P/bin/lss-emu, P/share/lss-emu/models/ (the MJCF examples, the model table),
#   the lss_emu Python package and its metadata (lss_emu-<version>.egg-info with
#   the pytest11 entry point, so pytest finds the plugin) where Debian's
#   /usr/bin/python3 reads it: P/lib/python3/dist-packages for P = /usr (the .deb),
#   else P/lib/python3.<minor>/dist-packages (/usr/local: site.getsitepackages()).
# `cpack --config build/CPackConfig.cmake` (from the build directory: `cpack -G DEB`)
# writes lss-emu_<version>_amd64.deb: prefix /usr, stripped binary, Depends
# computed by dpkg-shlibdeps (dpkg-dev) from the libraries it links, plus
# python3 and python3-serial for the package. The version is project(VERSION).
include(GNUInstallDirs)
# `cmake --install` and cpack install what is built (README: build lss-emu, then install)
# instead of building every test and benchmark first.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)
find_package(Python3 COMPONENTS Interpreter)
set(LSS_PYTHON_MINOR ${Python3_VERSION_MINOR})
if(NOT LSS_PYTHON_MINOR)
  set(LSS_PYTHON_MINOR 11)  # Debian 12's python3
endif()

install(TARGETS lss-emu RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lss-emu/models)

# The package's metadata, as pip would write it: name, version, the pytest11 entry point.
set(LSS_EGG_INFO ${CMAKE_BINARY_DIR}/packaging/lss_emu-${PROJECT_VERSION}.egg-info)
file(WRITE ${LSS_EGG_INFO}/PKG-INFO
     "Metadata-Version: 2.1\nName: lss-emu\nVersion: ${PROJECT_VERSION}\n"
     "Summary: Run lss-emu, an emulated bus of Lynxmotion Smart Servos, from Python and pytest\n"
     "Requires-Python: >=3.11\nRequires-Dist: pyserial>=3.4\nClassifier: Framework :: Pytest\n")
file(WRITE ${LSS_EGG_INFO}/top_level.txt "lss_emu\n")
file(READ ${PROJECT_SOURCE_DIR}/python/pyproject.toml LSS_PYPROJECT)
string(REGEX MATCH "\\[project\\.entry-points\\.pytest11\\]\n[^\n]*" LSS_ENTRY "${LSS_PYPROJECT}")
string(REGEX REPLACE "^[^\n]*\n\"?([^\" =]+)\"? *= *\"([^\"]+)\"$" "\\1 = \\2" LSS_ENTRY "${LSS_ENTRY}")
file(WRITE ${LSS_EGG_INFO}/entry_points.txt "[pytest11]\n${LSS_ENTRY}\n")
string(REGEX MATCH "\nversion = \"([^\"]+)\"" _ "${LSS_PYPROJECT}")
if(NOT CMAKE_MATCH_1 STREQUAL PROJECT_VERSION)
  message(FATAL_ERROR "python/pyproject.toml says version ${CMAKE_MATCH_1}, project(VERSION) ${PROJECT_VERSION}: make them one")
endif()

# The Python directory depends on the prefix the install runs with (cpack: /usr), so it is chosen then.
install(CODE "
  if(CMAKE_INSTALL_PREFIX STREQUAL \"/usr\")
    set(lss_py lib/python3/dist-packages)
  else()
    set(lss_py lib/python3.${LSS_PYTHON_MINOR}/dist-packages)
  endif()
  file(INSTALL \"${PROJECT_SOURCE_DIR}/python/lss_emu\" \"${LSS_EGG_INFO}\"
       DESTINATION \"\${CMAKE_INSTALL_PREFIX}/\${lss_py}\" PATTERN __pycache__ EXCLUDE PATTERN *.pyc EXCLUDE)
")

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME lss-emu)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "emulator of a bus of Lynxmotion Smart Servos (pty, TCP, RFC 2217, control API)")
set(CPACK_PACKAGE_CONTACT "lss-emu maintainers <lss-emu@localhost>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)  # RelWithDebInfo's debug info is most of the binary's size and packaging time
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # lss-emu_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_SECTION electronics)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # libmujoco2.2.2, libboost, libspdlog, ... as linked
set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3, python3-serial")
set(CPACK_PACKAGE_DIRECTORY ${CMAKE_BINARY_DIR}/packages)
include(CPack)
