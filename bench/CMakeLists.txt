find_package(benchmark REQUIRED)
# One benchmark executable per area; tools/bench runs them all.
function(uvms_add_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE benchmark::benchmark)
  uvms_set_warnings(${name})
endfunction()
