# Benchmarks print JSON (sizes, times, peak memory, machine); they are not tests.
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE pelletbpm_imaging CLI11::CLI11)
endforeach()
# The in-run surface re-detection reads a structure and calls the coupling library's provider.
if(TARGET pbpm_coupling)
  target_link_libraries(bench_surface_update PRIVATE pbpm_coupling pbpm_structure_io)
else()
  set_target_properties(bench_surface_update PROPERTIES EXCLUDE_FROM_ALL ON)
endif()
