/* dialog.h: the desktop's own file dialog for the editor's open and save
 * buttons (zenity or kdialog, found at run time; $STRATA_DIALOG names
 * another, or "none"). Where there is none, the panel's typed path serves. */
#ifndef ST_DIALOG_H
#define ST_DIALOG_H

#include <stdbool.h>
#include <stddef.h>

/* The dialog program this machine has (its path, in buf), or NULL. */
const char *st_dialog_program(char *buf, size_t n);

/* Asks for a file to open, or (`save`) a file to save to, starting at
 * `start` (may be NULL). Returns 1 with the path in `out`, 0 when the user
 * cancelled, -1 when there is no dialog or it could not run. Blocks until
 * the dialog closes. */
int st_dialog_file(bool save, const char *start, char *out, size_t n);

#endif
