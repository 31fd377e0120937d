find_package(GTest REQUIRED)
include(GoogleTest)

# epinet_add_test(NAME SOURCES... [LIBS lib...]): one GoogleTest binary, its tests run by ctest.
# Test sources mirror src/epinet/<layer>/; shared helpers live in support/, data in data/.
function(epinet_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    EPINET_SOURCE_DIR="${PROJECT_SOURCE_DIR}" EPINET_BINARY="$<TARGET_FILE:epinet>")
  add_dependencies(${name} epinet)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

epinet_add_test(test_core_io core/io_test.cc LIBS epinet_core)
epinet_add_test(test_core_progress core/progress_test.cc LIBS epinet_core)
epinet_add_test(test_core_hash core/hash_test.cc LIBS epinet_core)
epinet_add_test(test_core_journal core/journal_test.cc LIBS epinet_core)
epinet_add_test(test_core_output_set core/output_set_test.cc LIBS epinet_core)
epinet_add_test(test_core_thread_team core/thread_team_test.cc LIBS epinet_core)
epinet_add_test(test_core_closed_loop core/closed_loop_test.cc LIBS epinet_core)
epinet_add_test(test_core_format core/format_test.cc LIBS epinet_core)
epinet_add_test(test_lqr known_model/lqr_test.cc LIBS epinet_known_model epinet_learning epinet_plants)
epinet_add_test(test_models models/linear_model_test.cc LIBS epinet_plants)
epinet_add_test(test_linear_plant models/linear_plant_test.cc LIBS epinet_models)
epinet_add_test(test_learner learning/policy_iteration_test.cc LIBS epinet_jobs)
epinet_add_test(test_quadratic_features learning/quadratic_features_test.cc LIBS epinet_learning)
epinet_add_test(test_learner_loop learning/learner_loop_test.cc LIBS epinet_learning)
epinet_add_test(test_transitions learning/transitions_test.cc LIBS epinet_learning)
epinet_add_test(test_least_squares learning/least_squares_test.cc LIBS epinet_jobs)
epinet_add_test(test_least_squares_claims learning/least_squares_claims_test.cc LIBS epinet_jobs)
epinet_add_test(test_gram_kernels learning/gram_kernels_test.cc LIBS epinet_learning)
epinet_add_test(test_writers core/writers_test.cc LIBS epinet_core)
epinet_add_test(test_config setup/config_keys_test.cc LIBS epinet_plants)
epinet_add_test(test_plants plants/registry_test.cc plants/resolve_test.cc plants/problem_test.cc
                plants/pointmass_test.cc plants/cartpole_test.cc plants/mjcf_defaults_test.cc
                LIBS epinet_plants epinet_known_model)
epinet_add_test(test_cli cli/cli_test.cc LIBS epinet_jobs)
epinet_add_test(test_strategies learning/discount_annealing_test.cc learning/sample_reuse_test.cc
                learning/strategy_test.cc studies/beyond_paper_test.cc LIBS epinet_studies)
epinet_add_test(test_reproduce studies/reproduce_test.cc LIBS epinet_studies)
epinet_add_test(test_sweep studies/sweep_test.cc LIBS epinet_studies)
epinet_add_test(test_table_schema studies/table_schema_test.cc LIBS epinet_studies)
epinet_add_test(test_output_tables studies/output_tables_test.cc LIBS epinet_studies)
epinet_add_test(test_runner studies/runner_test.cc LIBS epinet_studies)
if(EPINET_RENDER)
  epinet_add_test(test_render render/render_test.cc LIBS epinet_render epinet_plants)
  epinet_add_test(test_render_cli cli/render_cli_test.cc LIBS epinet_jobs)
  epinet_add_test(test_demo_cli cli/demo_cli_test.cc LIBS epinet_jobs)
endif()
epinet_add_test(test_mujoco_linearize mujoco/linearize_test.cc LIBS epinet_jobs)
epinet_add_test(test_mujoco_plant mujoco/plant_test.cc LIBS epinet_mujoco epinet_plants)
epinet_add_test(test_mujoco_operating_point mujoco/operating_point_test.cc LIBS epinet_mujoco)
epinet_add_test(test_mujoco_model mujoco/model_test.cc LIBS epinet_mujoco)
epinet_add_test(test_mujoco_learn backends/mujoco_backend_test.cc LIBS epinet_jobs)
epinet_add_test(test_mjcf backends/mjcf_learn_test.cc LIBS epinet_jobs)
epinet_add_test(test_mujoco_gap jobs/gap_job_test.cc LIBS epinet_jobs)
epinet_add_test(test_roa jobs/roa_job_test.cc LIBS epinet_jobs)
epinet_add_test(test_learn_claims jobs/learn_claims_test.cc LIBS epinet_jobs)
epinet_add_test(test_learn_outputs jobs/learn_outputs_test.cc LIBS epinet_jobs)

# Install into a temporary prefix, build a consumer with find_package(epinet), run the installed
# binary from elsewhere.
if(NOT EPINET_SANITIZE)  # a consumer would need the sanitizer runtime too
add_test(NAME install.ConsumerAndRelocatedBinary
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install.ConsumerAndRelocatedBinary PROPERTIES TIMEOUT 600)
endif()

# The report (scripts/report.py): its claims, figures and report.html on a synthetic reproduce
# directory, the page opened in headless Chromium (screenshot, every figure loaded, no console
# errors); and the figure scripts (plot_gap.py, plot_roa.py) on hand-written outputs: every
# test_*.py of tests/report. Pure Python: the same under the sanitizers.
add_test(NAME report.HtmlInChromium
         COMMAND ${EPINET_PYTHON_DEFAULT} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/report
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(report.HtmlInChromium PROPERTIES TIMEOUT 600 ENVIRONMENT "MPLBACKEND=Agg")

# The Python module (tests/python, pytest): one ctest test per file. Not under the sanitizers: an
# ASan-instrumented extension cannot be loaded into an uninstrumented Python.
if(EPINET_PYTHON AND NOT EPINET_SANITIZE)
  foreach(file test_learn test_plant test_render test_install test_example test_env test_persist test_interrupt
               test_hardening)
    add_test(NAME python.${file}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/${file}.py
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python.${file} PROPERTIES TIMEOUT 600 ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;EPINET_BINARY=$<TARGET_FILE:epinet>;EPINET_BUILD_DIR=${PROJECT_BINARY_DIR};EPINET_SOURCE_DIR=${PROJECT_SOURCE_DIR};EPINET_PYTHON_INSTALL_DIR=${EPINET_PYTHON_INSTALL_DIR};MPLBACKEND=Agg")
  endforeach()
  # The tutorial notebook, executed headless (Debian's python3-nbconvert + python3-ipykernel):
  # nbconvert exits non-zero when a cell raises.
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import nbconvert, ipykernel"
                  RESULT_VARIABLE epinet_nbconvert_missing OUTPUT_QUIET ERROR_QUIET)
  if(epinet_nbconvert_missing EQUAL 0)
    add_test(NAME python.tutorial_notebook
             COMMAND ${Python3_EXECUTABLE} -m nbconvert --to notebook --execute
                     --ExecutePreprocessor.timeout=120 --ExecutePreprocessor.kernel_name=python3
                     --output-dir ${CMAKE_CURRENT_BINARY_DIR}/tutorial --output tutorial.executed.ipynb
                     ${PROJECT_SOURCE_DIR}/examples/tutorial.ipynb)
    set_tests_properties(python.tutorial_notebook PROPERTIES TIMEOUT 300 ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MPLBACKEND=module://matplotlib_inline.backend_inline;PYDEVD_DISABLE_FILE_VALIDATION=1")
  else()
    message(STATUS "epinet: python3-nbconvert/python3-ipykernel not found, the tutorial notebook is not tested")
  endif()
endif()

# The command line's promises (README "What is promised"): every bad input of the table is a
# clean exit 2 with one line and nothing written; output sets survive SIGKILL whole.
find_program(EPINET_TEST_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT EPINET_TEST_PYTHON)
  find_program(EPINET_TEST_PYTHON NAMES python3)
endif()
if(EPINET_TEST_PYTHON)
  add_test(NAME cli.BadInputTable
           COMMAND ${EPINET_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_input_test.py $<TARGET_FILE:epinet>
                   ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_inputs.txt)
  set_tests_properties(cli.BadInputTable PROPERTIES TIMEOUT 600 ENVIRONMENT "EPINET_DATA_DIR=${PROJECT_BINARY_DIR}/share/epinet")
  add_test(NAME cli.KillLeavesWholeSets
           COMMAND ${EPINET_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/kill_test.py $<TARGET_FILE:epinet> 12)
  set_tests_properties(cli.KillLeavesWholeSets PROPERTIES TIMEOUT 1200 ENVIRONMENT "EPINET_DATA_DIR=${PROJECT_BINARY_DIR}/share/epinet")
  # epinet sweep killed midway and resumed: the same runs.csv as an uninterrupted sweep.
  add_test(NAME cli.SweepKillAndResume
           COMMAND ${EPINET_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/sweep_resume_test.py $<TARGET_FILE:epinet>)
  set_tests_properties(cli.SweepKillAndResume PROPERTIES TIMEOUT 300 ENVIRONMENT "EPINET_DATA_DIR=${PROJECT_BINARY_DIR}/share/epinet")
  add_test(NAME docs.ReadmeMatchesTheProgram
           COMMAND ${EPINET_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/docs/readme_test.py $<TARGET_FILE:epinet>
                   ${PROJECT_SOURCE_DIR}/README.md ${CMAKE_CURRENT_SOURCE_DIR}/data/mjcf/off_axis_pole.xml)
  set_tests_properties(docs.ReadmeMatchesTheProgram PROPERTIES TIMEOUT 300 ENVIRONMENT "EPINET_DATA_DIR=${PROJECT_BINARY_DIR}/share/epinet")
  add_test(NAME cli.ReproduceResume
           COMMAND ${EPINET_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/resume_test.py $<TARGET_FILE:epinet> 5)
  set_tests_properties(cli.ReproduceResume PROPERTIES TIMEOUT 600 ENVIRONMENT "EPINET_DATA_DIR=${PROJECT_BINARY_DIR}/share/epinet")
endif()

# epinet sweep on a real Slurm: a private single-node cluster on localhost (tests/slurm/
# slurm_local.sh), a 4-shard sweep submitted with --slurm --submit, its merge compared byte for
# byte with a single-process sweep. Skipped (77) where Slurm cannot be started (not root, no
# slurm-wlm/munge).
add_test(NAME slurm.SweepArrayAndMerge
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm/sweep_slurm_test.sh $<TARGET_FILE:epinet> ${CMAKE_CURRENT_BINARY_DIR}/slurm-state)
set_tests_properties(slurm.SweepArrayAndMerge PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77 LABELS slurm RUN_SERIAL FALSE
                     ENVIRONMENT "EPINET_DATA_DIR=${PROJECT_BINARY_DIR}/share/epinet")
