#include "epinet/cli/cli.h"

int main(int argc, char** argv) { return epinet::RunCli(argc, argv); }
