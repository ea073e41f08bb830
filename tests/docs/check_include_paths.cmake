# A library's include path reaches its own headers and those of what it links, and nothing else
# (cmake/Headers.cmake). Compiles two one-line files with TARGET's include path, as its own
# sources are compiled: ALLOWED (a header of a library it links) must compile; FORBIDDEN (a
# header of a layer above it) must fail for want of the header. Arguments: CXX, INCLUDES (the
# target's include directories, joined by "|"), ALLOWED, FORBIDDEN, WORK (a scratch directory).
string(REPLACE "|" ";" dirs "${INCLUDES}")
set(flags "")
foreach(d IN LISTS dirs)
  list(APPEND flags "-I${d}")
endforeach()
file(MAKE_DIRECTORY "${WORK}")

function(compile header result_var output_var)
  string(MAKE_C_IDENTIFIER "${header}" name)
  set(src "${WORK}/${name}.cpp")
  file(WRITE "${src}" "#include \"${header}\"\n")
  execute_process(COMMAND "${CXX}" -std=c++17 -fsyntax-only ${flags}
                          "${src}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  set(${result_var} "${rc}" PARENT_SCOPE)
  set(${output_var} "${out}" PARENT_SCOPE)
endfunction()

compile("${ALLOWED}" rc out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${ALLOWED} should compile with this include path, but:\n${out}")
endif()
compile("${FORBIDDEN}" rc out)
if(rc EQUAL 0)
  message(FATAL_ERROR "${FORBIDDEN} compiled with a lower layer's include path")
endif()
if(NOT out MATCHES "No such file|file not found")  # GCC's words, clang's words
  message(FATAL_ERROR "${FORBIDDEN} failed, but not for want of the header:\n${out}")
endif()
message(STATUS "${ALLOWED}: reached; ${FORBIDDEN}: not reachable, as it must be")
