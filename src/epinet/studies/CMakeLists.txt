# The paper's experiments and the ones beyond it (one implementation each), the runner with its
# pool and shards, merge, and the launcher of the plotting scripts.
epinet_add_layer(studies SOURCES beyond_paper.cc reproduce.cc run_pool.cc sweep.cc DEPS epinet_jobs Threads::Threads)
