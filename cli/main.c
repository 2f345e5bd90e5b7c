/* strata: one binary; the command table is in commands.c. */
#include "commands.h"

int main(int argc, char **argv) { return st_cli_main(argc, argv); }
