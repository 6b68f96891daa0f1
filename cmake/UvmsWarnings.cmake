# uvms_set_warnings(<target>): the project's warning set, applied PRIVATE so
# consumers of a library are not forced to compile with it.
function(uvms_set_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual -Wnull-dereference)
endfunction()
