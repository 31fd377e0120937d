find_package(benchmark REQUIRED)

# epinet_add_bench(NAME SOURCES... [LIBS lib...])
function(epinet_add_bench name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark)
endfunction()

epinet_add_bench(bench_learner bench_learner.cc LIBS epinet_jobs)
if(EPINET_RENDER)
  epinet_add_bench(bench_render bench_render.cc LIBS epinet_jobs)
endif()
epinet_add_bench(bench_mujoco bench_mujoco.cc LIBS epinet_jobs)
