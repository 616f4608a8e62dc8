# analysis/: the library of porecompare (DESIGN.md layout). pbpm_fragments is header-only and
# dependency-free, so bpm-run's result writers use it as well.
add_library(pbpm_fragments INTERFACE)
target_include_directories(pbpm_fragments INTERFACE ${PROJECT_SOURCE_DIR})

# Distance transform, local thickness and pore sizes on the imaging core's bit masks.
if(TARGET pbpm_morphology)
  add_library(pbpm_analysis STATIC distance.cpp porosity.cpp)
  target_link_libraries(pbpm_analysis PUBLIC pbpm_imaging_base pbpm_fragments TBB::tbb PRIVATE pbpm_morphology)
endif()

# The simulated state porecompare voxelizes (structure.h5 or a results snapshot).
add_library(pbpm_model_state STATIC model_state.cpp)
target_link_libraries(pbpm_model_state PUBLIC pelletbpm_common PRIVATE pbpm_structure_io)

# The HTML report's pieces (inline SVG plots, embedded PNG): no dependencies.
add_library(pbpm_report STATIC report.cpp)
target_include_directories(pbpm_report PUBLIC ${PROJECT_SOURCE_DIR})
