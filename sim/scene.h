/*
 * scene.h - what stands around the robot: config/scenes/<scene>.ini.
 *
 *   [scene]    robot = config/robots/<robot>.ini, sim = config/sim/<robot>.ini,
 *              ground = true|false, ground_z_m (the floor height in the world frame)
 *   [boxN]     size_m = sx, sy, sz, xyz_m = x, y, z, rpy_rad = r, p, y (optional),
 *              mass_kg (0 or absent = static)
 *   [cylinderN] radius_m, length_m (along the local z), xyz_m, rpy_rad, mass_kg
 *   [sphereN]  radius_m, xyz_m, mass_kg
 *   [debris]   seed, n_boxes, region_min_m = x, y, region_max_m = x, y, base_z_m,
 *              size_min_m, size_max_m, density_kg_m3, settle_s, settle_v_max_m_s
 *            Every object may also give its contact compliance: contact_stiffness_n_m (N/m, > 0)
 *            and contact_damping_ns_m (N·s/m, >= 0, only with a stiffness): every contact that
 *            touches the object is then a spring-damper of these constants (world.c turns them
 *            into ODE's per-contact ERP/CFM); without them the sim config's contact_erp/cfm.
 * N runs from 1 to SIM_MAX_OBJECTS. Every number's unit is in its key; an
 * unknown section or key, a missing size or position, a non-positive size, a
 * negative mass, or a bad number is an error naming file, line, section and key.
 */
#ifndef SIM_SCENE_H
#define SIM_SCENE_H

#include <stddef.h>
#include <stdint.h>

#define SIM_MAX_OBJECTS 64
#define SIM_PATH_LEN 256

typedef enum { SIM_SHAPE_BOX = 0, SIM_SHAPE_CYLINDER, SIM_SHAPE_SPHERE } sim_shape_t;

typedef struct {
    sim_shape_t shape;
    double size_m[3]; /* box: sx, sy, sz; cylinder: radius, length, -; sphere: radius, -, - */
    double xyz_m[3];  /* centre in the world frame */
    double rpy_rad[3]; /* R = Rz(yaw)·Ry(pitch)·Rx(roll) */
    double mass_kg;    /* 0 = static (fixed to the world) */
    double contact_stiffness_n_m; /* > 0: contacts with it are this spring (N/m); 0: the sim config's ERP/CFM */
    double contact_damping_ns_m;  /* their damper (N·s/m), with a stiffness only */
    char name[24];     /* the section name, e.g. "box3" */
} sim_object_t;

/** The seeded debris generator's parameters (see debris.h). */
typedef struct {
    int enabled;
    uint64_t seed;
    int n_boxes;
    double region_min_m[2]; /* x, y of the footprint the box centres fall in */
    double region_max_m[2];
    double base_z_m;        /* height of the surface they are stacked on (ground or table top) */
    double size_min_m;      /* edge lengths drawn uniformly in [min, max] */
    double size_max_m;
    double density_kg_m3;
    double settle_s;        /* time they get to come to rest */
    double settle_v_max_m_s; /* after settling, every box must be slower than this */
} sim_debris_params_t;

typedef struct {
    char robot_file[SIM_PATH_LEN];
    char sim_file[SIM_PATH_LEN]; /* empty = simulator defaults */
    int ground;
    double ground_z_m;
    int n_objects;
    sim_object_t object[SIM_MAX_OBJECTS];
    sim_debris_params_t debris;
} sim_scene_t;

/** Default debris parameters (30 boxes of 6-16 cm at 400 kg/m³, 2 s to settle, 5 mm/s). */
void sim_debris_defaults(sim_debris_params_t *d);

/** Loads a scene file. Returns 0, or -1 with "file:line: [section] key: message" in err. */
int sim_scene_load(const char *path, sim_scene_t *s, char *err, size_t errlen);

#endif
