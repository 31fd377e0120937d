# What one command does: learn, linearize, gap, roa and render jobs with their writers.
epinet_add_layer(jobs SOURCES learn_job.cc linearize_job.cc gap_job.cc joint_gap_job.cc roa_job.cc roa_outputs.cc DEPS epinet_backends)
if(EPINET_RENDER)
  target_sources(epinet_jobs PRIVATE render_job.cc)
  target_link_libraries(epinet_jobs PUBLIC epinet_render)
  target_compile_definitions(epinet_jobs PUBLIC EPINET_WITH_RENDER)
endif()
