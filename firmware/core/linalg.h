/*
 * linalg.h - fixed-size vectors, rotations, frames and small dense matrices.
 *
 * All sizes are compile-time bounds (no VLAs, no malloc); matrices up to
 * LINALG_MAX_ROWS x LINALG_MAX_COLS are stored row-major in mat_t with their
 * used size in rows/cols. Units are whatever the caller's quantities carry.
 */
#ifndef ARM_LINALG_H
#define ARM_LINALG_H

#include "scalar.h"

#define LINALG_MAX_ROWS 6
#define LINALG_MAX_COLS 7

/** A 3-vector (m, m/s, rad/s, N, … as the caller's quantity). */
typedef struct {
    real_t x[3];
} vec3_t;

/** A 3x3 matrix, row-major: m[row][col]. Rotations are mat3_t with R·Rᵀ = I. */
typedef struct {
    real_t m[3][3];
} mat3_t;

/** A rigid transform: p_parent = R·p_child + p. p in m. */
typedef struct {
    mat3_t R;
    vec3_t p;
} frame_t;

/** A dense matrix of up to 6x7 entries; the used block is rows x cols. */
typedef struct {
    int rows;
    int cols;
    real_t a[LINALG_MAX_ROWS][LINALG_MAX_COLS];
} mat_t;

/* Operations (linalg.c) are declared below. */

#endif /* ARM_LINALG_H */
