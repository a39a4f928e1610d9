/*
 * study_vocab.c — the study's vocabulary: the names of the knobs and the metrics, each knob's h
 * and each metric's unit, and the number formats of rung values (contracts in study.h and
 * study_vocab.h). A leaf: it includes no other file of src/study but the headers.
 */
#include <stdio.h>
#include <stdlib.h>

#include "codec.h"
#include "study_vocab.h"

static const char *const knob_names[STUDY_KNOB_COUNT] = {"Q", "head", "eps", "rtol"};
static const char *const knob_hs[STUDY_KNOB_COUNT] = {"1/Q", "1/head_nf", "eps", "rtol"};
static const char *const err_names[STUDY_ERR_COUNT] = {
    "frequency",        "vsl_per_beat",        "mean_abs_curvature", "waveform",
    "waveform_phase_0", "waveform_phase_0.25", "waveform_phase_0.5", "waveform_phase_0.75"};
static const char *const err_units[STUDY_ERR_COUNT] = {
    "relative", "relative", "relative_L2", "rad", "rad", "rad", "rad", "rad"};

const char *study_knob_name(study_knob k)
{
    return (int)k >= 0 && k < STUDY_KNOB_COUNT ? knob_names[k] : "?";
}

const char *study_knob_h(study_knob k)
{
    return (int)k >= 0 && k < STUDY_KNOB_COUNT ? knob_hs[k] : "?";
}

const char *study_err_name(study_err e)
{
    return (int)e >= 0 && e < STUDY_ERR_COUNT ? err_names[e] : "?";
}

const char *study_err_unit(study_err e)
{
    return (int)e >= 0 && e < STUDY_ERR_COUNT ? err_units[e] : "?";
}

/* rtol / 100 rounded to 12 significant digits, so that 1e-5 gives atol 1e-07, the same double
 * the scene text "1e-07" decodes to. */
double study_atol_of(double rtol)
{
    char tmp[40];
    snprintf(tmp, sizeof tmp, "%.12g", rtol / 100.0);
    return strtod(tmp, NULL);
}

/* codec_format_real of v into buf (cap bytes): the text a rung's label and value are read as. */
void study_format_value(char *buf, size_t cap, double v)
{
    char tmp[CODEC_REAL_MAX];
    codec_format_real(v, tmp);
    snprintf(buf, cap, "%s", tmp);
}
