# Settings: the one struct a run is configured by and the one table of config keys (JSON in and out).
epinet_add_layer(setup SOURCES settings.cc config_keys.cc DEPS epinet_models epinet_learning)
