# C examples of the smoothcontact C API, each one a ctest test.
#
#   cargo build --release
#   cmake -S examples_c -B examples_c/build -DSMOOTHCONTACT_LIB_DIR=$PWD/target/release
#   cmake --build examples_c/build && ctest --test-dir examples_c/build --output-on-failure
#
# tests/c_examples.rs does exactly this as part of `cargo test --release`.
cmake_minimum_required(VERSION 3.16)
project(smoothcontact_examples LANGUAGES C)
enable_testing()

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)

set(SMOOTHCONTACT_LIB_DIR "" CACHE PATH
    "Directory with libsmoothcontact.so as built by Cargo (target/release)")
set(SMOOTHCONTACT_INCLUDE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../include" CACHE PATH
    "Directory with smoothcontact.h")

if(NOT SMOOTHCONTACT_LIB_DIR)
  message(FATAL_ERROR "Set -DSMOOTHCONTACT_LIB_DIR to the directory of libsmoothcontact.so "
                      "(e.g. target/release after `cargo build --release`)")
endif()
find_library(SMOOTHCONTACT_LIBRARY
  NAMES ${CMAKE_SHARED_LIBRARY_PREFIX}smoothcontact${CMAKE_SHARED_LIBRARY_SUFFIX}
  PATHS "${SMOOTHCONTACT_LIB_DIR}" NO_DEFAULT_PATH)
if(NOT SMOOTHCONTACT_LIBRARY)
  message(FATAL_ERROR "No shared smoothcontact library in ${SMOOTHCONTACT_LIB_DIR}")
endif()
if(NOT EXISTS "${SMOOTHCONTACT_INCLUDE_DIR}/smoothcontact.h")
  message(FATAL_ERROR "No smoothcontact.h in ${SMOOTHCONTACT_INCLUDE_DIR}")
endif()
message(STATUS "smoothcontact: ${SMOOTHCONTACT_LIBRARY}, header in ${SMOOTHCONTACT_INCLUDE_DIR}")

# Cargo's cdylib has no SONAME: link it as -lsmoothcontact and find it through the rpath.
add_library(smoothcontact SHARED IMPORTED)
set_target_properties(smoothcontact PROPERTIES
  IMPORTED_LOCATION "${SMOOTHCONTACT_LIBRARY}"
  IMPORTED_NO_SONAME TRUE
  INTERFACE_INCLUDE_DIRECTORIES "${SMOOTHCONTACT_INCLUDE_DIR}")

set(WARNINGS -Wall -Wextra -Wpedantic -Werror)

function(sc_example name source)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE ${WARNINGS})
  target_link_libraries(${name} PRIVATE smoothcontact m)
  set_target_properties(${name} PROPERTIES BUILD_RPATH "${SMOOTHCONTACT_LIB_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 900)
endfunction()

# The header on its own, as C11 ...
sc_example(header_c header_c.c)

# ... and as C++, when there is a C++ compiler.
include(CheckLanguage)
check_language(CXX)
if(CMAKE_CXX_COMPILER)
  enable_language(CXX)
  set(CMAKE_CXX_STANDARD 11)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  sc_example(header_cpp header_cpp.cpp)
else()
  message(STATUS "No C++ compiler: header_cpp is not built")
endif()

# The static library links with the line the header documents (-lpthread -ldl -lm).
find_library(SMOOTHCONTACT_STATIC_LIBRARY
  NAMES ${CMAKE_STATIC_LIBRARY_PREFIX}smoothcontact${CMAKE_STATIC_LIBRARY_SUFFIX}
  PATHS "${SMOOTHCONTACT_LIB_DIR}" NO_DEFAULT_PATH)
if(SMOOTHCONTACT_STATIC_LIBRARY)
  add_executable(header_c_static header_c.c)
  target_compile_options(header_c_static PRIVATE ${WARNINGS})
  target_include_directories(header_c_static PRIVATE "${SMOOTHCONTACT_INCLUDE_DIR}")
  target_link_libraries(header_c_static PRIVATE "${SMOOTHCONTACT_STATIC_LIBRARY}" pthread dl m)
  add_test(NAME header_c_static COMMAND header_c_static)
else()
  message(STATUS "No static smoothcontact library: header_c_static is not built")
endif()

# Every exported function with every kind of bad argument.
sc_example(bad_input bad_input.c)

# A bar hanging under gravity reaches the static elongation rho g L^2 / (2 E).
sc_example(hanging_bar hanging_bar.c)

# A soft cube dropped on a kinematic ground rests on it, within the penetration tolerance,
# and the contact impulses balance its weight.
sc_example(drop_on_ground drop_on_ground.c)

# The implicit surface of an icosphere: the distance to the sphere near it (smooth, to the
# mesh's resolution), the background far away, the exact distance to the mesh (polygonal).
sc_example(implicit_sphere implicit_sphere.c)

# Coulomb friction: a soft block sticks below the friction angle and slides with
# g (sin - mu cos) above it, in any azimuth.
sc_example(incline incline.c)
