# structure/: the bonded-particle structure and what builds it. Each library is its own section.

# --- pbpm_structure_io: structure.h5 reader/writer + .xdmf sidecar ----------------------------
# Depends only on HDF5 and common (no OpenVDB/ITK), so it builds on the solver/GPU machine and
# with -DPELLETBPM_IMAGING=OFF. HDF5's C++ API is linked publicly for the tests and tools that
# inspect or build structure files with it; the library itself uses the C API.
find_package(HDF5 REQUIRED COMPONENTS C CXX)
add_library(pbpm_structure_io STATIC structure_io.cpp xdmf.cpp conductivity.cpp)
target_link_libraries(pbpm_structure_io PUBLIC pelletbpm_common hdf5::hdf5 hdf5::hdf5_cpp)

# --- pbpm_structure_gen: the structure generator of Sect. 2.2.2 (ct2bpm build) -----------------
# Hull, force-biased packing, pore carving, bonding, bond trimming, flux normalization and the
# pipeline with its TOML configuration. It voxelizes with the imaging library (OpenVDB/ITK
# machine only), so it exists only with PELLETBPM_IMAGING; pelletbpm_imaging is defined later
# (imaging/ comes after structure/), which target_link_libraries resolves at generate time.
if(PELLETBPM_IMAGING)
  find_package(tomlplusplus CONFIG REQUIRED)
  add_library(pbpm_structure_gen STATIC hull.cpp packing.cpp carving.cpp bonding.cpp trimming.cpp
              normalize.cpp pipeline.cpp build_config.cpp)
  target_link_libraries(pbpm_structure_gen PUBLIC pbpm_structure_io pelletbpm_imaging
                        PRIVATE tomlplusplus::tomlplusplus)
  # ct2bpm (apps/), bench_build and bench_packing (bench/) are created after this directory; link them once the
  # top-level CMakeLists.txt is done. (Moving these lines into apps/ and bench/ would do as well.)
  function(pbpm_link_structure_gen)
    foreach(t ct2bpm bench_build bench_packing)
      if(TARGET ${t})
        target_link_libraries(${t} PRIVATE pbpm_structure_gen)
      endif()
    endforeach()
  endfunction()
  cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL pbpm_link_structure_gen)
endif()
