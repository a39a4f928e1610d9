/*
 * study_int.h — declarations shared by the files of src/study and nobody else: the knob and
 * metric vocabulary the writers need, the number formats, and the text buffer behind every
 * writer.
 *
 * A study_text accumulates printf-formatted text in an arch_buf. Failures are sticky: after
 * the first ENOMEM every append is a no-op and study_text_take returns NULL, so writers check
 * once at the end.
 */
#ifndef ARCHSIM_STUDY_INT_H
#define ARCHSIM_STUDY_INT_H

#include <stddef.h>

#include "study.h"

const char *study_knob_h(study_knob k);  /* "1/Q", "1/head_nf", "eps", "rtol" */
const char *study_err_unit(study_err e); /* "relative", "relative_L2", "rad" */

/* rtol / 100 rounded to 12 significant digits (the atol of an rtol rung). */
double study_atol_of(double rtol);

/* codec_format_real of v into buf (cap bytes). */
void study_format_value(char *buf, size_t cap, double v);

typedef struct {
    arch_buf buf;
    int oom;
} study_text;

void study_text_init(study_text *t);
void study_text_printf(study_text *t, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
void study_text_puts(study_text *t, const char *s);
/* A finite v in codec_format_real form; nothing for NaN and infinities (an empty CSV cell). */
void study_text_real(study_text *t, double v);
/* The text (malloc'ed, NUL-terminated; caller frees), or NULL after a failure. t is emptied. */
char *study_text_take(study_text *t);

#endif
