# Builds smoothcontact through Cargo and installs it for C and C++ hosts (Linux):
#
#   cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
#   cmake --build build
#   cmake --install build --prefix /opt/smoothcontact
#
# installs, under the prefix:
#   lib/libsmoothcontact.so.X.Y.Z             the shared library, debug info split off, SONAME
#   lib/libsmoothcontact.so.X.Y -> .so.X.Y.Z   libsmoothcontact.so.X.Y (what hosts record)
#   lib/libsmoothcontact.so -> .so.X.Y         for -lsmoothcontact
#   lib/.debug/libsmoothcontact.so.X.Y.Z.debug the split debug info (gdb finds it by the
#                                              .gnu_debuglink; SMOOTHCONTACT_INSTALL_DEBUG)
#   lib/libsmoothcontact.a                     the static library, without debug info
#   include/smoothcontact.h, include/smoothcontact.hpp
#   lib/cmake/smoothcontact/                   find_package(smoothcontact): the targets
#                                              smoothcontact::smoothcontact (shared) and
#                                              smoothcontact::smoothcontact_static
#   lib/pkgconfig/smoothcontact.pc             pkg-config smoothcontact (relocatable)
#
# add_subdirectory() of this directory gives the same two targets, built in the build tree.
# Cargo is always run (it decides what is stale); its target directory is
# SMOOTHCONTACT_CARGO_TARGET_DIR (default: <build>/cargo; point it at the checkout's target/
# to reuse what `cargo build --release` already built). The library is always built with
# Cargo's release profile, whatever CMAKE_BUILD_TYPE says.
cmake_minimum_required(VERSION 3.16)

# The one version: Cargo.toml's [package] version (its first `version = "..."` line).
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml" _sc_version_line
     REGEX "^version = \"[0-9]+\\.[0-9]+\\.[0-9]+\"" LIMIT_COUNT 1)
string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" _sc_version "${_sc_version_line}")
if(NOT _sc_version)
  message(FATAL_ERROR "smoothcontact: no `version = \"X.Y.Z\"` line in Cargo.toml")
endif()

project(smoothcontact
  VERSION ${_sc_version}
  DESCRIPTION "Frictional contact on smooth elastic solids, with a C ABI"
  LANGUAGES C)

if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux")
  message(FATAL_ERROR "smoothcontact: the CMake build and install support Linux only so far "
                      "(the SONAME and symlink layout are ELF); build with cargo elsewhere")
endif()

include(GNUInstallDirs)
find_package(Threads REQUIRED)

find_program(SMOOTHCONTACT_CARGO cargo HINTS "$ENV{CARGO_HOME}/bin" "$ENV{HOME}/.cargo/bin")
if(NOT SMOOTHCONTACT_CARGO)
  message(FATAL_ERROR "smoothcontact: cargo was not found (install Rust, or set -DSMOOTHCONTACT_CARGO=/path/to/cargo)")
endif()
set(SMOOTHCONTACT_CARGO_TARGET_DIR "${CMAKE_CURRENT_BINARY_DIR}/cargo" CACHE PATH
    "Cargo's target directory for the library build")
set(SMOOTHCONTACT_CARGO_FLAGS "" CACHE STRING "More arguments for `cargo build` (a ;-list)")
option(SMOOTHCONTACT_INSTALL_DEBUG "Install the split debug info under <libdir>/.debug" ON)
# objcopy splits the debug info off; without it the libraries are installed as Cargo built them.
find_program(SMOOTHCONTACT_OBJCOPY NAMES objcopy ${CMAKE_OBJCOPY})

set(_sc_soversion "${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}")
set(_sc_real_name "libsmoothcontact.so.${PROJECT_VERSION}")
set(_sc_soname "libsmoothcontact.so.${_sc_soversion}")
set(_sc_stage "${CMAKE_CURRENT_BINARY_DIR}/stage")
set(_sc_cargo_out "${SMOOTHCONTACT_CARGO_TARGET_DIR}/release")

# Cargo builds the cdylib and the staticlib; the stage script splits the debug info, strips,
# and lays out the real file, the SONAME link and the development link.
add_custom_target(smoothcontact_cargo ALL
  COMMAND "${SMOOTHCONTACT_CARGO}" build --release --lib
          --manifest-path "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml"
          --target-dir "${SMOOTHCONTACT_CARGO_TARGET_DIR}" ${SMOOTHCONTACT_CARGO_FLAGS}
  COMMAND "${CMAKE_COMMAND}"
          "-DSHARED=${_sc_cargo_out}/libsmoothcontact.so"
          "-DSTATIC=${_sc_cargo_out}/libsmoothcontact.a"
          "-DSTAGE=${_sc_stage}"
          "-DREAL_NAME=${_sc_real_name}"
          "-DSONAME=${_sc_soname}"
          "-DOBJCOPY=${SMOOTHCONTACT_OBJCOPY}"
          -P "${CMAKE_CURRENT_SOURCE_DIR}/cmake/stage.cmake"
  BYPRODUCTS "${_sc_stage}/${_sc_real_name}" "${_sc_stage}/${_sc_soname}" "${_sc_stage}/libsmoothcontact.so"
             "${_sc_stage}/libsmoothcontact.a"
  WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
  COMMENT "cargo build --release --lib (smoothcontact ${PROJECT_VERSION})"
  USES_TERMINAL
  VERBATIM)

# The targets for add_subdirectory() users, named as the installed package names them.
# INTERFACE libraries over the staged files: they depend on the Cargo build, and consumers
# link the files by path (the linker records the SONAME; CMake adds the stage directory to
# the build rpath).
add_library(smoothcontact INTERFACE)
add_dependencies(smoothcontact smoothcontact_cargo)
target_include_directories(smoothcontact INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(smoothcontact INTERFACE "${_sc_stage}/libsmoothcontact.so")
add_library(smoothcontact::smoothcontact ALIAS smoothcontact)

add_library(smoothcontact_static INTERFACE)
add_dependencies(smoothcontact_static smoothcontact_cargo)
target_include_directories(smoothcontact_static INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(smoothcontact_static INTERFACE "${_sc_stage}/libsmoothcontact.a" Threads::Threads
                      ${CMAKE_DL_LIBS} m)
add_library(smoothcontact::smoothcontact_static ALIAS smoothcontact_static)
# The shared library's file, for hosts that dlopen it (the package sets the same variable).
set(SMOOTHCONTACT_SHARED_LIBRARY_FILE "${_sc_stage}/${_sc_real_name}" CACHE INTERNAL "")

# --- install
install(FILES "${_sc_stage}/${_sc_real_name}" DESTINATION "${CMAKE_INSTALL_LIBDIR}"
        PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
# Symlinks are installed as symlinks.
install(FILES "${_sc_stage}/${_sc_soname}" "${_sc_stage}/libsmoothcontact.so"
        DESTINATION "${CMAKE_INSTALL_LIBDIR}")
install(FILES "${_sc_stage}/libsmoothcontact.a" DESTINATION "${CMAKE_INSTALL_LIBDIR}")
if(SMOOTHCONTACT_INSTALL_DEBUG AND SMOOTHCONTACT_OBJCOPY)
  install(FILES "${_sc_stage}/.debug/${_sc_real_name}.debug" DESTINATION "${CMAKE_INSTALL_LIBDIR}/.debug")
endif()
install(FILES include/smoothcontact.h include/smoothcontact.hpp DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")

# The package files find their prefix from where they are installed, so an installed tree
# can be moved (or installed with `cmake --install --prefix P`, which this configure
# cannot know).
set(_sc_cmake_dir "${CMAKE_INSTALL_LIBDIR}/cmake/smoothcontact")
file(RELATIVE_PATH SC_CONFIG_TO_PREFIX "/prefix/${_sc_cmake_dir}" "/prefix")
file(RELATIVE_PATH SC_PC_TO_PREFIX "/prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/prefix")
set(SC_LIBDIR "${CMAKE_INSTALL_LIBDIR}")
set(SC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
set(SC_REAL_NAME "${_sc_real_name}")
set(SC_SONAME "${_sc_soname}")
configure_file(cmake/smoothcontactConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/smoothcontactConfig.cmake" @ONLY)
configure_file(cmake/smoothcontact.pc.in "${CMAKE_CURRENT_BINARY_DIR}/smoothcontact.pc" @ONLY)
include(CMakePackageConfigHelpers)
# Before 1.0 only the same MAJOR.MINOR is compatible (the SONAME changes with the minor).
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/smoothcontactConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/smoothcontactConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/smoothcontactConfigVersion.cmake"
        DESTINATION "${_sc_cmake_dir}")
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/smoothcontact.pc" DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
