/* commands.h: the headless subcommands of the strata binary (docs/DESIGN.md
 * section 7), and the command line that dispatches to them, to the
 * benchmarks (bench/bench.h) and to the editor (editor/edit.h).
 *
 * Each takes the arguments after its name and returns the process exit code:
 * 0 on success, 1 after printing one error line on stderr.
 */
#ifndef ST_COMMANDS_H
#define ST_COMMANDS_H

int st_cmd_new(int argc, char **argv);
int st_cmd_info(int argc, char **argv);
int st_cmd_pyramid(int argc, char **argv);
int st_cmd_trace(int argc, char **argv);
int st_cmd_export(int argc, char **argv);
int st_cmd_sculpt(int argc, char **argv);
int st_cmd_render(int argc, char **argv);

/* The whole command line: `strata ARGS...` dispatched to its command (argv
 * as main gets it). Returns the process exit code. */
int st_cli_main(int argc, char **argv);

#endif
