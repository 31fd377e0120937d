# The command line: flag parsing only, every subcommand calls a job or a study.
add_executable(epinet main.cc cli.cc demo_command.cc learn_command.cc mujoco_commands.cc reproduce_command.cc sweep_command.cc)
target_link_libraries(epinet PRIVATE epinet_studies CLI11::CLI11)
if(EPINET_RENDER)
  target_sources(epinet PRIVATE render_command.cc)
endif()
