# Settings (JSON configs, resolved once) and the control problem they define.
epinet_add_layer(setup SOURCES settings.cc problem.cc DEPS epinet_models epinet_known_model epinet_learning)
