# coupling/: the imaging implementations of the solver's small interfaces (solver/external_area.h),
# linked by bpm-run. Needs the imaging core (voxelization, morphology, surface).
if(TARGET pbpm_voxelize AND TARGET pbpm_morphology AND TARGET pbpm_solver)
  add_library(pbpm_coupling STATIC imaging_area_provider.cpp)
  target_link_libraries(pbpm_coupling PUBLIC pbpm_solver PRIVATE pbpm_voxelize pbpm_morphology TBB::tbb)
endif()
