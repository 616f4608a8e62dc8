# Solver benchmarks (print JSON; not tests). Added from solver/CMakeLists.txt so that they build
# without the imaging libraries.
add_executable(bench_cpu_step bench_cpu_step.cpp)
target_link_libraries(bench_cpu_step PRIVATE pbpm_solver CLI11::CLI11)
target_include_directories(bench_cpu_step PRIVATE ${PROJECT_SOURCE_DIR}/bench)

# GPU step benchmark (the CUDA target is defined after this file is read: guard on the flag, the
# target name resolves at generate time).
if(PELLETBPM_HAVE_CUDA AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_gpu_step.cpp)
  add_executable(bench_gpu_step bench_gpu_step.cpp)
  target_link_libraries(bench_gpu_step PRIVATE pbpm_solver_cuda CLI11::CLI11)
  target_include_directories(bench_gpu_step PRIVATE ${PROJECT_SOURCE_DIR}/bench)
  # The traffic experiment of issue 12 (records + gather against fixed-point atomics; CUDA only).
  add_executable(bench_atomics bench_atomics.cu)
  set_target_properties(bench_atomics PROPERTIES CUDA_STANDARD 17 CUDA_STANDARD_REQUIRED ON)
endif()

# Speed against error of the precisions (CPU float/double; GPU too when CUDA is built).
add_executable(bench_precision bench_precision.cpp)
target_link_libraries(bench_precision PRIVATE pbpm_solver CLI11::CLI11)
target_include_directories(bench_precision PRIVATE ${PROJECT_SOURCE_DIR}/bench)
if(PELLETBPM_HAVE_CUDA)
  target_link_libraries(bench_precision PRIVATE pbpm_solver_cuda)
  target_compile_definitions(bench_precision PRIVATE PBPM_BENCH_CUDA)
endif()

# Transport pass (thermal only): CPU, and CUDA when it is built.
add_executable(bench_transport bench_transport.cpp)
target_link_libraries(bench_transport PRIVATE pbpm_solver CLI11::CLI11)
target_include_directories(bench_transport PRIVATE ${PROJECT_SOURCE_DIR}/bench)
if(PELLETBPM_HAVE_CUDA)
  target_link_libraries(bench_transport PRIVATE pbpm_solver_cuda)
  target_compile_definitions(bench_transport PRIVATE PBPM_BENCH_CUDA)
endif()
