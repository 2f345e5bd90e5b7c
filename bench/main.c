/* strata bench: which benchmark a command line asks for (bench.h). */
#include <string.h>

#include "bench.h"

int st_cmd_bench(int argc, char **argv)
{
    if (argc >= 1 && !strcmp(argv[0], "frames"))
        return st_bench_frames(argc - 1, argv + 1);
    if (argc >= 1 && !strcmp(argv[0], "brushes"))
        return st_bench_brushes(argc - 1, argv + 1);
    if (argc >= 1 && !strcmp(argv[0], "rebuild"))
        return st_bench_rebuild(argc - 1, argv + 1);
    if (argc >= 1 && !strcmp(argv[0], "scale"))
        return st_bench_scale(argc - 1, argv + 1);
    if (argc >= 1 && !strcmp(argv[0], "soak"))
        return st_bench_soak(argc - 1, argv + 1);
    if (argc >= 1 && !strcmp(argv[0], "methods"))
        return st_bench_methods(argc - 1, argv + 1);
    if (argc >= 1 && !strcmp(argv[0], "views"))
        return st_bench_views(argc - 1, argv + 1);
    return st_cmd_bench_report(argc, argv);
}
