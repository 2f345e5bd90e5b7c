/* commands.h: the headless subcommands of the strata binary (DESIGN section 7).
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
int st_cmd_bench(int argc, char **argv);
int st_cmd_render(int argc, char **argv);
int st_cmd_edit(int argc, char **argv);
int st_cmd_bench_report(int argc, char **argv);

struct st_presets;
/* Loads the brush presets from `dir` (NULL: the default folder), warning on
 * stderr about each bad one. */
int st_cmd_load_presets(const char *cmd, const char *dir, struct st_presets *out);

#endif
