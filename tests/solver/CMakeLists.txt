# Solver tests: analytic validation of each law in full runs, numerics (energy, determinism,
# Newton's third law), the neighbour list and the hard cases. Label `solver`; the CUDA test of the
# shared model functions is labelled `gpu` only (it needs a device; CI excludes it).
include(GoogleTest)
function(pbpm_solver_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE pbpm_solver GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} PROPERTIES LABELS solver DISCOVERY_TIMEOUT 60)
endfunction()

foreach(t test_models test_contact test_bond_modes test_lattice test_neighbor test_hard_cases test_run_events test_simd)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}.cpp)
    pbpm_solver_test(${t})
  endif()
endforeach()

if(PELLETBPM_HAVE_CUDA AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_models_gpu.cu)
  add_executable(test_models_gpu test_models_gpu.cu)
  target_link_libraries(test_models_gpu PRIVATE GTest::gtest_main CUDA::cudart_static)
  target_include_directories(test_models_gpu PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  # CMake 3.25 (Debian 12) knows no CUDA20 dialect for nvcc; the models need only C++17.
  set_target_properties(test_models_gpu PROPERTIES CUDA_STANDARD 17 CUDA_STANDARD_REQUIRED ON)
  # Compiled as the solver's CUDA code is: without FMA contraction (PELLETBPM_CUDA_FMA off) the
  # device evaluates every law bit for bit as the host does, and the test demands exactly that.
  if(NOT PELLETBPM_CUDA_FMA)
    target_compile_options(test_models_gpu PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-fmad=false>)
    target_compile_definitions(test_models_gpu PRIVATE PBPM_TEST_NO_FMA=1)
  endif()
  # Discovery would run the binary at build time; register it as one test instead.
  add_test(NAME test_models_gpu COMMAND test_models_gpu)
  set_tests_properties(test_models_gpu PROPERTIES LABELS gpu)
endif()

# CPU-vs-GPU comparison of the whole CUDA backend (label gpu; skips itself without a device).
if(TARGET pbpm_solver_cuda AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_cuda_backend.cpp)
  add_executable(test_cuda_backend test_cuda_backend.cpp)
  target_link_libraries(test_cuda_backend PRIVATE pbpm_solver_cuda GTest::gtest_main)
  target_include_directories(test_cuda_backend PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/..)
  add_test(NAME test_cuda_backend COMMAND test_cuda_backend)
  set_tests_properties(test_cuda_backend PROPERTIES LABELS gpu TIMEOUT 300)
endif()

# One file per group of laws in models/ (label solver).
foreach(t test_conversion_laws)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/models/${t}.cpp)
    add_executable(${t} models/${t}.cpp)
    target_link_libraries(${t} PRIVATE pbpm_solver GTest::gtest_main)
    gtest_discover_tests(${t} PROPERTIES LABELS solver DISCOVERY_TIMEOUT 60)
  endif()
endforeach()

# CPU-vs-GPU comparison of the transport pass (label gpu; skips itself without a device).
if(TARGET pbpm_solver_cuda AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_cuda_transport.cpp)
  add_executable(test_cuda_transport test_cuda_transport.cpp)
  target_link_libraries(test_cuda_transport PRIVATE pbpm_solver_cuda GTest::gtest_main)
  target_include_directories(test_cuda_transport PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME test_cuda_transport COMMAND test_cuda_transport)
  set_tests_properties(test_cuda_transport PROPERTIES LABELS gpu TIMEOUT 300)
endif()
