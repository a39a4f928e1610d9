/*
 * study_int.h — declarations shared by the files of src/study and nobody else: the knob and
 * metric vocabulary the writers need and the number formats. The writers append to a codec_buf
 * (codec.h), whose failures are sticky: they check once at the end (codec_buf_take is NULL).
 */
#ifndef ARCHSIM_STUDY_INT_H
#define ARCHSIM_STUDY_INT_H

#include <stddef.h>

#include "codec.h"
#include "study.h"

const char *study_knob_h(study_knob k);  /* "1/Q", "1/head_nf", "eps", "rtol" */
const char *study_err_unit(study_err e); /* "relative", "relative_L2", "rad" */

/* rtol / 100 rounded to 12 significant digits (the atol of an rtol rung). */
double study_atol_of(double rtol);

/* codec_format_real of v into buf (cap bytes). */
void study_format_value(char *buf, size_t cap, double v);

/* A finite v in codec_format_real form appended to t; nothing for NaN and infinities (an
 * empty CSV cell). */
void study_text_real(codec_buf *t, double v);

#endif
