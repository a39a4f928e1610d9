/*
 * arch_int.h — engine-internal declarations shared between the engine's .c files and its unit
 * tests. Nothing outside src/engine and tests/ includes this header.
 */
#ifndef ARCH_INT_H
#define ARCH_INT_H

#include "arch.h"

/* Index (1-based) of the last joint that carries an active moment [model.md 0 D2]. */
size_t arch_scene_j_ell(const arch_scene *sc);

#endif
