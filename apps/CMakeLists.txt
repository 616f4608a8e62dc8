# ct2bpm: CT volume -> mask, surface, structure (needs the imaging libraries: OpenVDB, ITK).
if(PELLETBPM_IMAGING)
  find_package(nlohmann_json CONFIG REQUIRED)
  file(GLOB CT2BPM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ct2bpm/*.cpp)
  add_executable(ct2bpm ${CT2BPM_SOURCES})
  target_link_libraries(ct2bpm PRIVATE pelletbpm_imaging CLI11::CLI11 nlohmann_json::nlohmann_json)
endif()

# bpm-run: scene.toml (+ structure.h5) -> results.h5 (solver/io/run.h). Links the CUDA backend
# when it is built; otherwise --backend cuda is refused with exit code 2.
if(TARGET pbpm_solver_io)
  add_executable(bpm-run bpm-run/main.cpp)
  target_link_libraries(bpm-run PRIVATE pbpm_solver_io CLI11::CLI11)
  if(TARGET pbpm_solver_cuda)
    target_link_libraries(bpm-run PRIVATE pbpm_solver_cuda)
    target_compile_definitions(bpm-run PRIVATE PBPM_HAVE_CUDA_BACKEND=1)
  endif()
  # In-run surface re-detection (Sect. 2.5.2) needs the imaging core; without it such scenes are refused.
  if(TARGET pbpm_coupling)
    target_link_libraries(bpm-run PRIVATE pbpm_coupling)
    target_compile_definitions(bpm-run PRIVATE PBPM_HAVE_IMAGING_AREAS=1)
  endif()
endif()

# porecompare: model vs CT porosity and pores (analysis/); reads CT volumes like ct2bpm.
if(PELLETBPM_IMAGING AND TARGET pbpm_analysis AND TARGET pbpm_model_state)
  add_executable(porecompare porecompare/main.cpp ct2bpm/mask_source.cpp ct2bpm/report.cpp)
  target_link_libraries(porecompare PRIVATE pbpm_analysis pbpm_model_state pbpm_report pbpm_structure_gen pelletbpm_imaging
                        CLI11::CLI11 nlohmann_json::nlohmann_json)
endif()

# pelletbpm: the study driver (docs/study.md): runs ct2bpm, bpm-run and porecompare stage by stage.
find_package(tomlplusplus CONFIG QUIET)
if(TARGET bpm-run AND TARGET porecompare AND tomlplusplus_FOUND)
  add_executable(pelletbpm pelletbpm/main.cpp pelletbpm/stages.cpp pelletbpm/sweep.cpp)
  target_link_libraries(pelletbpm PRIVATE pelletbpm_common pbpm_report tomlplusplus::tomlplusplus CLI11::CLI11 TBB::tbb
                        nlohmann_json::nlohmann_json)
  target_include_directories(pelletbpm PRIVATE ${PROJECT_SOURCE_DIR})
endif()
