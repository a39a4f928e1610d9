/*
 * study_vocab.h — the study's vocabulary (study_vocab.c), shared by the files of src/study and
 * nobody else: a leaf below study.c (planning, analysis) and study_text.c / study_json.c (the
 * outputs), so that those do not include each other. study_knob_name and study_err_name are
 * public (study.h).
 */
#ifndef ARCHSIM_STUDY_VOCAB_H
#define ARCHSIM_STUDY_VOCAB_H

#include <stddef.h>

#include "study.h"

const char *study_knob_h(study_knob k);  /* "1/Q", "1/head_nf", "eps", "rtol" */
const char *study_err_unit(study_err e); /* "relative", "relative_L2", "rad" */

/* rtol / 100 rounded to 12 significant digits (the atol of an rtol rung). */
double study_atol_of(double rtol);

/* codec_format_real of v into buf (cap bytes). */
void study_format_value(char *buf, size_t cap, double v);

#endif
