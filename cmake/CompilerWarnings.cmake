# hips_set_warnings(<target>): the project's warning set; -Werror when HIPS_WERROR (CI).
# Not -Wnull-dereference: GCC 12 reports it from inside Eigen on aarch64 at -O3 (flow-sensitive
# false positives, as its manual warns).
function(hips_set_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow -Wnon-virtual-dtor
    -Wold-style-cast -Wcast-align -Wunused -Woverloaded-virtual
    -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
  if(HIPS_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
