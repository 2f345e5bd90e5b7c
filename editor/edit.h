/* edit.h: the editor's entry point, `strata [edit] ...` (docs/DESIGN.md section 7).
 * Takes the arguments after the command's name; returns the exit code (0, 1
 * after one error line, or 128 + a signal that stopped it), as the commands
 * of cli/commands.h. Runs the GLFW editor where there is a display, and
 * renders headlessly where there is none. Not reentrant. */
#ifndef ST_EDIT_H
#define ST_EDIT_H

int st_cmd_edit(int argc, char **argv);

#endif
