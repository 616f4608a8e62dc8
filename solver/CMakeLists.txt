# The solver library: models (header-only pure laws), state, neighbour list, time-step estimate,
# the CPU backend and the host driver. No OpenVDB/ITK (it must build on the GPU machine).
add_library(pbpm_solver STATIC
  scene.cpp
  scene_builder.cpp
  state.cpp
  state_convert.cpp
  neighbor.cpp
  timestep_estimate.cpp
  conversion/transport.cpp
  cpu/cpu_backend.cpp
  simulation.cpp)
target_link_libraries(pbpm_solver PUBLIC pelletbpm_common TBB::tbb)

if(PELLETBPM_BENCH AND EXISTS ${PROJECT_SOURCE_DIR}/bench/solver/CMakeLists.txt)
  add_subdirectory(${PROJECT_SOURCE_DIR}/bench/solver ${PROJECT_BINARY_DIR}/bench/solver)
endif()

# The CUDA backend (solver/cuda/, docs/solver-gpu.md). Kernels call the same PBPM_HD laws as the
# CPU backend. FMA contraction is off by default so that double (and float) results match the CPU
# backend to the last bit; PELLETBPM_CUDA_FMA=ON trades that for speed (results then agree to
# rounding, ~1e-15 relative per operation).
if(PELLETBPM_HAVE_CUDA)
  option(PELLETBPM_CUDA_FMA "Let nvcc contract a*b+c into FMA in the solver kernels" OFF)
  add_library(pbpm_solver_cuda STATIC
    cuda/cuda_backend.cu
    cuda/bonds.cu
    cuda/contacts.cu
    cuda/neighbor.cu
    cuda/integrate.cu
    cuda/transport.cu)
  target_link_libraries(pbpm_solver_cuda PUBLIC pbpm_solver CUDA::cudart_static)
  # CMake 3.25 (Debian 12) knows no CUDA20 dialect for nvcc; the solver headers need only C++17.
  set_target_properties(pbpm_solver_cuda PROPERTIES
    CUDA_SEPARABLE_COMPILATION OFF
    CUDA_STANDARD 17
    CUDA_STANDARD_REQUIRED ON
    POSITION_INDEPENDENT_CODE ON)
  target_compile_options(pbpm_solver_cuda PRIVATE
    $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr -lineinfo>
    $<$<AND:$<COMPILE_LANGUAGE:CUDA>,$<NOT:$<BOOL:${PELLETBPM_CUDA_FMA}>>>:-fmad=false>)
endif()

# --- pbpm_solver_io: the bpm-run scene file (TOML), results.h5 + .xdmf + history.csv, and the run
# driver (solver/io/run.h). Host-only; toml++ and HDF5 (through pbpm_structure_io, which also reads
# structure.h5), no OpenVDB/ITK, no CUDA (a program passes the CUDA backend in as a factory).
find_package(tomlplusplus CONFIG QUIET)
if(TARGET pbpm_structure_io AND tomlplusplus_FOUND)
  add_library(pbpm_solver_io STATIC io/scene_toml.cpp io/scene_toml_write.cpp io/results_h5.cpp io/history_table.cpp io/results_sidecars.cpp
              io/scene_toml_conversion.cpp
              io/results_checkpoint.cpp io/run.cpp io/run_thermal.cpp io/coupled.cpp)
  target_link_libraries(pbpm_solver_io PUBLIC pbpm_solver pbpm_structure_io PRIVATE tomlplusplus::tomlplusplus pbpm_fragments
                        pbpm_model_state)
else()
  message(STATUS "PelletBPM: toml++ not found, building without pbpm_solver_io and bpm-run")
endif()
