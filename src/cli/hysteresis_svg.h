/*
 * hysteresis_svg.h — the hysteresis picture: one quantity against a stepped parameter, for each
 * continuation path its up branch (solid line, filled markers) and its down branch (dashed, open
 * markers), arrows the way the path went (paper Fig. 3c). Pure drawing into a FILE.
 */
#ifndef ARCHSIM_HYSTERESIS_SVG_H
#define ARCHSIM_HYSTERESIS_SVG_H

#include <stddef.h>
#include <stdio.h>

typedef struct {
    double x, y;
} hyst_point;

/* One path: its label ("M = 900") and its two branches, each in the order it was run. */
typedef struct {
    const char *label;
    const hyst_point *up;
    size_t n_up;
    const hyst_point *down;
    size_t n_down;
} hyst_series;

/* A standalone SVG 1.1 picture of the n series into fp. Returns 0, or -1 when there is no
 * point to draw or a write failed. */
int hyst_svg(FILE *fp, const hyst_series *s, size_t n, const char *title, const char *xlabel,
             const char *ylabel);

#endif
