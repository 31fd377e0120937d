#include "cli.h"

int main(int argc, char** argv) { return epinet::RunCli(argc, argv); }
