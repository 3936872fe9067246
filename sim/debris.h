/*
 * debris.h - the seeded generator of randomly stacked boxes in front of the
 * robot (the debris of Jeong & Lee's reaching experiment). Pure function of
 * its parameters: the same seed gives the same boxes on every machine.
 *
 * Boxes are drawn one after another: edge lengths uniform in [size_min,
 * size_max], centre x, y uniform in the region, yaw uniform in [-π/2, π/2),
 * and dropped onto whatever is already there (the highest top among the
 * boxes whose footprint overlaps, else base_z_m) with a 1 mm gap. A spot is
 * kept only if the box is carried there (its centre over the middle half of
 * the footprint of the box it lands on) and the stack stays at most three
 * boxes high; otherwise it is redrawn (up to 256 times, then the last draw
 * is used). They are then let settle under gravity in the world
 * (sim_world_load_scene), which checks that they come to rest.
 */
#ifndef SIM_DEBRIS_H
#define SIM_DEBRIS_H

#include "scene.h"

/**
 * Writes d->n_boxes boxes (at most max) into out, named "debris1".. .
 * Returns the number written, or -1 if the parameters are not usable.
 */
int sim_debris_generate(const sim_debris_params_t *d, sim_object_t *out, int max);

#endif
