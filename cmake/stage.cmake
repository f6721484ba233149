# Lays out the libraries Cargo built (SHARED, STATIC) in STAGE, as they are installed:
#   STAGE/REAL_NAME                 the shared library without debug info, with a
#                                   .gnu_debuglink to .debug/REAL_NAME.debug
#   STAGE/.debug/REAL_NAME.debug    its debug info
#   STAGE/SONAME -> REAL_NAME, STAGE/libsmoothcontact.so -> SONAME
#   STAGE/libsmoothcontact.a        the static library without debug info
# OBJCOPY empty: the files are copied as they are. Run by CMakeLists.txt after each cargo build.
foreach(var SHARED STATIC STAGE REAL_NAME SONAME)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "stage.cmake: -D${var}=... is required")
  endif()
endforeach()
foreach(file "${SHARED}" "${STATIC}")
  if(NOT EXISTS "${file}")
    message(FATAL_ERROR "stage.cmake: ${file} does not exist (did cargo build the cdylib and staticlib?)")
  endif()
endforeach()

file(MAKE_DIRECTORY "${STAGE}/.debug")

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE status ERROR_VARIABLE err)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "stage.cmake: `${ARGN}` failed (${status}): ${err}")
  endif()
endfunction()

set(debug_file "${STAGE}/.debug/${REAL_NAME}.debug")
if(OBJCOPY)
  # Only when Cargo's output changed: the staged copy is older than it.
  if(NOT EXISTS "${STAGE}/${REAL_NAME}" OR "${SHARED}" IS_NEWER_THAN "${STAGE}/${REAL_NAME}")
    run("${OBJCOPY}" --only-keep-debug "${SHARED}" "${debug_file}")
    # The debuglink names the file (basename) and its CRC; gdb looks for it in the library's
    # directory and its .debug/ subdirectory.
    run("${OBJCOPY}" --strip-debug "--add-gnu-debuglink=${debug_file}" "${SHARED}" "${STAGE}/${REAL_NAME}.tmp")
    file(RENAME "${STAGE}/${REAL_NAME}.tmp" "${STAGE}/${REAL_NAME}")
  endif()
  if(NOT EXISTS "${STAGE}/libsmoothcontact.a" OR "${STATIC}" IS_NEWER_THAN "${STAGE}/libsmoothcontact.a")
    run("${OBJCOPY}" --strip-debug "${STATIC}" "${STAGE}/libsmoothcontact.a.tmp")
    file(RENAME "${STAGE}/libsmoothcontact.a.tmp" "${STAGE}/libsmoothcontact.a")
  endif()
else()
  run("${CMAKE_COMMAND}" -E copy_if_different "${SHARED}" "${STAGE}/${REAL_NAME}")
  run("${CMAKE_COMMAND}" -E copy_if_different "${STATIC}" "${STAGE}/libsmoothcontact.a")
endif()
file(CREATE_LINK "${REAL_NAME}" "${STAGE}/${SONAME}" SYMBOLIC)
file(CREATE_LINK "${SONAME}" "${STAGE}/libsmoothcontact.so" SYMBOLIC)
