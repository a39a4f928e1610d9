/*
 * study_int.h — declarations shared by the output writers of src/study (study_text.c,
 * study_json.c) and nobody else: the vocabulary (study_vocab.h) and a text helper. The writers
 * append to a codec_buf (codec.h), whose failures are sticky: they check once at the end
 * (codec_buf_take is NULL).
 */
#ifndef ARCHSIM_STUDY_INT_H
#define ARCHSIM_STUDY_INT_H

#include <stddef.h>

#include "codec.h"
#include "study.h"
#include "study_vocab.h"

/* A finite v in codec_format_real form appended to t; nothing for NaN and infinities (an
 * empty CSV cell). */
void study_text_real(codec_buf *t, double v);

#endif
