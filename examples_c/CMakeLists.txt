# C and C++ examples of the smoothcontact API, each one a ctest test. A downstream project of
# the library: it uses the targets smoothcontact::smoothcontact (shared) and
# smoothcontact::smoothcontact_static, from
#   - the installed package (SMOOTHCONTACT_FROM=package, the default; find_package, so pass
#     -DCMAKE_PREFIX_PATH=<install prefix>), or
#   - the source tree (SMOOTHCONTACT_FROM=source: add_subdirectory(..), built through cargo).
#
#   cmake -S . -B build && cmake --build build && cmake --install build --prefix /tmp/sc
#   cmake -S examples_c -B examples_c/build -DCMAKE_PREFIX_PATH=/tmp/sc
#   cmake --build examples_c/build && ctest --test-dir examples_c/build --output-on-failure
#
# tests/c_examples.rs does exactly this as part of `cargo test --release`.
cmake_minimum_required(VERSION 3.16)
project(smoothcontact_examples LANGUAGES C)
enable_testing()

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)

set(SMOOTHCONTACT_FROM "package" CACHE STRING "Where the library comes from: package or source")
set_property(CACHE SMOOTHCONTACT_FROM PROPERTY STRINGS package source)
if(SMOOTHCONTACT_FROM STREQUAL "package")
  find_package(smoothcontact REQUIRED)
elseif(SMOOTHCONTACT_FROM STREQUAL "source")
  add_subdirectory("${CMAKE_CURRENT_SOURCE_DIR}/.." smoothcontact)
else()
  message(FATAL_ERROR "SMOOTHCONTACT_FROM = '${SMOOTHCONTACT_FROM}': use package or source")
endif()
if(NOT SMOOTHCONTACT_SHARED_LIBRARY_FILE)
  message(FATAL_ERROR "smoothcontact did not set SMOOTHCONTACT_SHARED_LIBRARY_FILE")
endif()
message(STATUS "smoothcontact (${SMOOTHCONTACT_FROM}): ${SMOOTHCONTACT_SHARED_LIBRARY_FILE}")

set(WARNINGS -Wall -Wextra -Wpedantic -Werror)

# -DSC_SANITIZE=ON: the examples (not the Rust library, which Rust checks) built with
# AddressSanitizer and UndefinedBehaviorSanitizer, any finding fatal. The library's
# allocations go through the sanitizer's malloc like the host's, so a host-side overflow of
# a buffer the library filled, a double free of a handle or a leak of one is reported.
option(SC_SANITIZE "Build the examples with -fsanitize=address,undefined" OFF)
if(SC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
set(SC_FUZZ_CALLS 3000 CACHE STRING "Calls of the fuzz_api ctest run")

function(sc_example name source)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE ${WARNINGS})
  target_link_libraries(${name} PRIVATE smoothcontact::smoothcontact m)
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
  # The C++17 layer, smoothcontact.hpp.
  sc_example(cpp_wrapper cpp_wrapper.cpp)
  set_target_properties(cpp_wrapper PROPERTIES CXX_STANDARD 17)
else()
  message(STATUS "No C++ compiler: header_cpp is not built")
endif()

# The static library, with the libraries its target names (Threads, libdl, libm).
add_executable(header_c_static header_c.c)
target_compile_options(header_c_static PRIVATE ${WARNINGS})
target_link_libraries(header_c_static PRIVATE smoothcontact::smoothcontact_static)
add_test(NAME header_c_static COMMAND header_c_static)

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

# Cloth (a shell) draped over a kinematic sphere: never inside it, corners below the equator.
sc_example(drape drape.c)
sc_example(self_contact self_contact.c)

# The grasp: two soft fingertips squeeze a rigid glass and lift it 10 cm without letting it
# slip (less than 1 mm against the fingertips).
sc_example(grasp grasp.c)

# The API fuzzer: random call sequences (live, stale, foreign and forged ids; NULLs; wrong
# counts; NaN, inf and huge values; degenerate meshes; dt from 5e-324 to 1e9 s) against a
# status-precedence oracle and a twin world; a fixed seed budget here (some 15 s), long runs
# by hand: fuzz_api --seed N --calls M.
add_executable(fuzz_api fuzz_api.c)
target_compile_options(fuzz_api PRIVATE ${WARNINGS})
target_link_libraries(fuzz_api PRIVATE smoothcontact::smoothcontact m)
add_test(NAME fuzz_api COMMAND fuzz_api --seed 1 --calls ${SC_FUZZ_CALLS})
set_tests_properties(fuzz_api PROPERTIES TIMEOUT 600)

# Caching and callbacks: save/step/restore/step bitwise equal (same world and a twin, 1 and 2
# threads), the interrupt callback (SC_INTERRUPTED, world unchanged), the log callback (a
# substep split, on the calling thread).
find_package(Threads REQUIRED)
sc_example(host_state host_state.c)
target_link_libraries(host_state PRIVATE Threads::Threads)

# A plugin's lifecycle: dlopen, use, dlclose, three times; /proc/self/maps shows the library
# gone after each dlclose, and sc_world_destroy leaves no thread behind. Not linked against
# the library: it loads the file by path.
find_package(Threads REQUIRED)
add_executable(reload reload.c)
target_compile_options(reload PRIVATE ${WARNINGS})
target_compile_definitions(reload PRIVATE "SC_LIBRARY_PATH=\"${SMOOTHCONTACT_SHARED_LIBRARY_FILE}\"")
target_include_directories(reload PRIVATE
  $<TARGET_PROPERTY:smoothcontact::smoothcontact,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(reload PRIVATE Threads::Threads ${CMAKE_DL_LIBS} m)
add_test(NAME reload COMMAND reload)
set_tests_properties(reload PROPERTIES TIMEOUT 900)
# The same with an 8 x 8 x 8-cell cube (3072 tets): faer picks its supernodal factorisation,
# whose dense kernels keep thread-local buffers with destructors; a 1-thread world runs them on
# a thread of its own (joined at sc_world_destroy), not on the host's, so dlclose still unloads.
add_test(NAME reload_large_scene COMMAND reload "${SMOOTHCONTACT_SHARED_LIBRARY_FILE}" 8)
set_tests_properties(reload_large_scene PROPERTIES TIMEOUT 900)
if(SMOOTHCONTACT_FROM STREQUAL "source")
  add_dependencies(reload smoothcontact_cargo)
endif()
if(SC_SANITIZE)
  # Each dlopen/dlclose cycle leaves the allocations the library's statics held (some 13 KB,
  # docs/known-issues.md); LeakSanitizer reports them once the library is unmapped.
  set_tests_properties(reload reload_large_scene PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endif()
