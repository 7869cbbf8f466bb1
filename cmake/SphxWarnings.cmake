# sphx_set_warnings(<target>): the project's warning set, as errors when SPHX_WERROR is on.
function(sphx_set_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
    -Wnull-dereference -Wdouble-promotion -Wimplicit-fallthrough)
  if(SPHX_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
