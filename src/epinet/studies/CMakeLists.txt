# The paper's experiments and the ones beyond it (one implementation each), the runner with its
# pool and shards, merge, and the launcher of the plotting scripts.
epinet_add_layer(studies SOURCES beyond_paper.cc output_tables.cc reproduce.cc run_pool.cc runner.cc sweep.cc table_schema.cc
                 DEPS epinet_jobs Threads::Threads)
