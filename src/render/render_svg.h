/*
 * render_svg.h — the one SVG writer of the project: the document envelope, elements with
 * printf-formatted attributes, escaped text, polylines point by point and the colour maps. The
 * run's pictures (render.h), the study's work-precision plot (src/study) and the sweep's phase
 * map (`archsim phase`) are all written with it.
 *
 * Every function appends to a caller-owned codec_buf (codec.h) whose failure is sticky, so a
 * picture checks codec_buf_status once at the end. Attribute text is formatted with printf
 * (the caller chooses the precision of its coordinates); "" means no attributes. Element
 * content is either markup the caller wrote (numbers, character references such as &#954;) or
 * plain text, which is escaped (&, <, >, ", '). Only basic elements are meant (svg, g, rect,
 * line, polyline, circle, text), so that any viewer and a simple XML checker accept the output.
 * Reentrant; no I/O.
 */
#ifndef ARCHSIM_RENDER_SVG_H
#define ARCHSIM_RENDER_SVG_H

#include <stddef.h>

#include "codec.h"

#if defined(__GNUC__)
#define RENDER_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define RENDER_PRINTF(a, b)
#endif

/* <svg ...> root of width x height px (viewBox the same), sans-serif at font_size px, and a white
 * background rectangle. */
void render_svg_begin(codec_buf *b, double width, double height, double font_size);
/* </svg> and the final newline. */
void render_svg_end(codec_buf *b);

/* <name ATTRS/> (markup NULL) or <name ATTRS>markup</name>, then a newline. */
void render_svg_el(codec_buf *b, const char *name, const char *markup, const char *attr_fmt, ...)
    RENDER_PRINTF(4, 5);
/* <name ATTRS>escaped text</name> and a newline. */
void render_svg_el_text(codec_buf *b, const char *name, const char *text, const char *attr_fmt,
                        ...) RENDER_PRINTF(4, 5);
/* <name ATTRS> and a newline (a group); render_svg_close writes </name> and a newline. */
void render_svg_open(codec_buf *b, const char *name, const char *attr_fmt, ...)
    RENDER_PRINTF(3, 4);
void render_svg_close(codec_buf *b, const char *name);

/* A polyline: begin writes <polyline ATTRS points=", each point "x,y " with two decimals, end
 * closes the element. */
void render_svg_polyline_begin(codec_buf *b, const char *attr_fmt, ...) RENDER_PRINTF(2, 3);
void render_svg_point(codec_buf *b, double x, double y);
void render_svg_polyline_end(codec_buf *b);

/* Text with &, <, >, " and ' replaced by character references. */
void render_svg_put_escaped(codec_buf *b, const char *text);

/* Colour maps into "#rrggbb": sequential (viridis-like) for v in [0, 1], diverging (blue - white
 * - red) for v in [-1, 1]; out of range values are clamped. */
void render_svg_sequential(double v, char out[8]);
void render_svg_diverging(double v, char out[8]);

#endif
