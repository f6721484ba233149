# A host project that takes smoothcontact with add_subdirectory() of the source tree
# (tests/c_examples.rs builds it; the library is built through cargo by the subdirectory).
#   cmake -S tests/downstream -B build -DSMOOTHCONTACT_SOURCE_DIR=$PWD
cmake_minimum_required(VERSION 3.16)
project(smoothcontact_downstream LANGUAGES C)
enable_testing()

set(SMOOTHCONTACT_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../.." CACHE PATH "The smoothcontact checkout")
add_subdirectory("${SMOOTHCONTACT_SOURCE_DIR}" smoothcontact)

add_executable(free_fall free_fall.c)
target_link_libraries(free_fall PRIVATE smoothcontact::smoothcontact m)
add_test(NAME free_fall COMMAND free_fall)

add_executable(free_fall_static free_fall.c)
target_link_libraries(free_fall_static PRIVATE smoothcontact::smoothcontact_static)
add_test(NAME free_fall_static COMMAND free_fall_static)
