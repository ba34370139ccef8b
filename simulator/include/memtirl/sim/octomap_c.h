/**
 * @file octomap_c.h
 * @brief C interface to the workspace octomap::OcTree (the simulator is C;
 *        OctoMap is C++). No exception crosses this boundary: every call
 *        returns an error code instead.
 */
#ifndef MEMTIRL_SIM_OCTOMAP_C_H
#define MEMTIRL_SIM_OCTOMAP_C_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sim_octomap sim_octomap_t;

/** New empty tree with leaf size @p resolution metres; NULL on failure. */
sim_octomap_t *sim_octomap_create(double resolution);
void sim_octomap_destroy(sim_octomap_t *m);
/** Forgets every node (a full update rebuilds the map from a new depth image). */
void sim_octomap_clear(sim_octomap_t *m);
double sim_octomap_resolution(const sim_octomap_t *m);
/** Marks the voxels containing the @p n points pts[3*i..3*i+2] occupied. */
int sim_octomap_insert_hits(sim_octomap_t *m, const double *pts, int n);
/** Number of leaf nodes (after pruning). */
size_t sim_octomap_num_leaves(const sim_octomap_t *m);
/** 1 if the voxel at (x, y, z) is known and occupied, else 0. */
int sim_octomap_is_occupied(const sim_octomap_t *m, double x, double y, double z);
/**
 * Highest top face (metres) of any occupied voxel whose centre lies within
 * @p radius (horizontally) of the segment (x0,y0)-(x1,y1) and between z_lo and
 * z_hi; returns -1e9 when there is none.
 */
double sim_octomap_max_z_near_segment(const sim_octomap_t *m, double x0, double y0, double x1,
                                      double y1, double radius, double z_lo, double z_hi);
/**
 * Serialises the tree with OcTree::writeBinary (the .bt format) into
 * buf[0..cap). Stores the size in *len. Returns 0, or -1 if it does not fit.
 */
int sim_octomap_write(const sim_octomap_t *m, uint8_t *buf, size_t cap, size_t *len);
/** Replaces the tree by the one in buf (writeBinary bytes). Returns 0 or -1. */
int sim_octomap_read(sim_octomap_t *m, const uint8_t *buf, size_t len);
/** Writes a .bt file for octovis. Returns 0 or -1. */
int sim_octomap_write_file(const sim_octomap_t *m, const char *path);

#ifdef __cplusplus
}
#endif
#endif
