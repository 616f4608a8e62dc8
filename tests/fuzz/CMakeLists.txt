# libFuzzer targets (clang only; scripts/fuzz.sh configures build/fuzz with clang, ASan and UBSan
# and runs each for a bounded time on its corpus in tests/fuzz/corpus/<target>/).
foreach(t scene structure results ct_headers)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_scene PRIVATE pbpm_solver_io)
target_link_libraries(fuzz_structure PRIVATE pbpm_structure_io)
target_link_libraries(fuzz_results PRIVATE pbpm_model_state)
# The header scanners need no ITK: their two files are compiled in (pbpm_ct_io, which links ITK, is
# not built in the fuzz configuration).
target_sources(fuzz_ct_headers PRIVATE ${PROJECT_SOURCE_DIR}/imaging/ct_headers.cpp ${PROJECT_SOURCE_DIR}/imaging/ct_tiff.cpp)
target_link_libraries(fuzz_ct_headers PRIVATE pbpm_imaging_base pelletbpm_common)
