# End-to-end runs of the programs on small data, and their bad-input behaviour.

# The scripts' python3 reads results files (numpy, h5py: Debian's, scripts/install-deps.sh). A
# python3 earlier on PATH (pyenv, a virtualenv) may lack them: the tests run with the first python3
# that imports both on the PATH at configure time, /usr/bin's first.
set(PELLETBPM_TEST_PYTHON_DIR "")
foreach(py /usr/bin/python3 python3)
  find_program(_pbpm_py NAMES ${py} NO_CACHE)
  if(_pbpm_py)
    execute_process(COMMAND ${_pbpm_py} -c "import numpy, h5py" RESULT_VARIABLE _pbpm_py_rc OUTPUT_QUIET ERROR_QUIET)
    if(_pbpm_py_rc EQUAL 0)
      get_filename_component(PELLETBPM_TEST_PYTHON_DIR ${_pbpm_py} DIRECTORY)
      break()
    endif()
  endif()
  unset(_pbpm_py)
endforeach()
if(NOT PELLETBPM_TEST_PYTHON_DIR)
  message(WARNING "PelletBPM: no python3 with numpy and h5py found (scripts/install-deps.sh installs them); "
                  "the end-to-end tests that read results files will fail")
endif()
if(TARGET ct2bpm)
  add_test(NAME Apps.ct2bpm_pipeline
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ct2bpm_pipeline.sh $<TARGET_FILE:ct2bpm>
                   ${CMAKE_CURRENT_BINARY_DIR}/ct2bpm_pipeline)
  add_test(NAME Apps.ct2bpm_bad_input
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ct2bpm_bad_input.sh $<TARGET_FILE:ct2bpm>
                   ${CMAKE_CURRENT_BINARY_DIR}/ct2bpm_bad_input)
  set_tests_properties(Apps.ct2bpm_pipeline Apps.ct2bpm_bad_input PROPERTIES LABELS apps TIMEOUT 300)
endif()
# ct2bpm build (structure generator): outputs, determinism, bad input.
if(TARGET ct2bpm AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/ct2bpm_build.sh)
  add_test(NAME Apps.ct2bpm_build
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ct2bpm_build.sh $<TARGET_FILE:ct2bpm>
                   ${CMAKE_CURRENT_BINARY_DIR}/ct2bpm_build)
  set_tests_properties(Apps.ct2bpm_build PROPERTIES LABELS "apps;structure" TIMEOUT 300)
endif()
# The README's main job (scripts/run-demo.sh) on the small phantom sample.
if(TARGET ct2bpm)
  add_test(NAME Apps.run_demo_sample
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/run-demo.sh ${PROJECT_BINARY_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/run_demo_sample --sample)
  set_tests_properties(Apps.run_demo_sample PROPERTIES LABELS apps TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "devol: +[0-9]+ history rows")
endif()
# The study driver: stages, content-hash skipping, dry run, interrupt and resume, bad study files.
if(TARGET pelletbpm)
  add_test(NAME Apps.pelletbpm
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pelletbpm.sh $<TARGET_FILE:pelletbpm> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/pelletbpm)
  set_tests_properties(Apps.pelletbpm PROPERTIES LABELS apps TIMEOUT 300 PASS_REGULAR_EXPRESSION "all cases pass")
endif()
# docs/examples/generator.toml is the default generator configuration, key for key.
if(TARGET ct2bpm)
  add_test(NAME Apps.generator_example
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/generator_example.sh $<TARGET_FILE:ct2bpm> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/generator_example)
  set_tests_properties(Apps.generator_example PROPERTIES LABELS "apps;structure" TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "identical to the default build")
endif()
# The compression test's hand-over of a results snapshot (bpm-run --structure r.h5:last).
if(TARGET ct2bpm AND TARGET bpm-run)
  add_test(NAME Apps.compression_handover
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/compression_handover.sh $<TARGET_FILE:ct2bpm> $<TARGET_FILE:bpm-run>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/compression_handover)
  set_tests_properties(Apps.compression_handover PROPERTIES LABELS "apps;solver" TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "all cases pass")
endif()
# porecompare's report rendered by headless Chromium (installed by scripts/install-deps.sh).
find_program(PELLETBPM_CHROMIUM NAMES chromium chromium-browser google-chrome)
if(TARGET porecompare AND PELLETBPM_CHROMIUM)
  add_test(NAME Apps.report_screenshot
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_screenshot.sh $<TARGET_FILE:ct2bpm> $<TARGET_FILE:porecompare>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/report_screenshot)
  set_tests_properties(Apps.report_screenshot PROPERTIES LABELS "apps;analysis" TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "pore-blue pixels: ok")
elseif(TARGET porecompare)
  message(STATUS "PelletBPM: no chromium found; Apps.report_screenshot is not added (scripts/install-deps.sh installs it)")
endif()
# porecompare end to end and its bad input.
if(TARGET porecompare AND TARGET bpm-run)
  add_test(NAME Apps.porecompare
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/porecompare.sh $<TARGET_FILE:ct2bpm> $<TARGET_FILE:bpm-run>
                   $<TARGET_FILE:porecompare> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/porecompare)
  set_tests_properties(Apps.porecompare PROPERTIES LABELS "apps;analysis" TIMEOUT 300)
  # every program's outputs on a full disk (a file-size limit): exit 2, nothing left behind
  add_test(NAME Apps.full_disk
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/full_disk.sh $<TARGET_FILE:ct2bpm> $<TARGET_FILE:bpm-run>
                   $<TARGET_FILE:porecompare> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/full_disk)
  set_tests_properties(Apps.full_disk PROPERTIES LABELS apps TIMEOUT 300)
endif()

# Every test here finds that python3 first.
if(PELLETBPM_TEST_PYTHON_DIR)
  get_property(_pbpm_app_tests DIRECTORY PROPERTY TESTS)
  if(_pbpm_app_tests)
    set_property(TEST ${_pbpm_app_tests} APPEND PROPERTY ENVIRONMENT "PATH=${PELLETBPM_TEST_PYTHON_DIR}:$ENV{PATH}")
  endif()
endif()
