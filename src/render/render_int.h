/*
 * render_int.h — declarations shared by the files of src/render and nobody else.
 */
#ifndef ARCHSIM_RENDER_INT_H
#define ARCHSIM_RENDER_INT_H

#include "arch.h"

/* Fill err (when non-NULL) with code and msg (no field); returns code. */
arch_status render_fail(arch_error *err, arch_status code, const char *msg);

#endif
