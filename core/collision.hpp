// Signed distances between primitive shapes (sphere, capsule, box, half-space), the formulas of
// kinematics/collision/primitives.py (its docstring derives them) for one pair at a time.
// A pose is a row-major 4x4 (world coordinates of the shape's centre); params as in Python.
#pragma once

#include <cstdint>

namespace fk {
namespace collision {

enum Kind : int64_t { SPHERE = 0, CAPSULE = 1, BOX = 2, HALFSPACE = 3 };

// Signed distance (negative: minus the penetration depth); witness points into wa, wb (3 each).
double pair_distance(int64_t ka, const double* Ta, const double* pa, int64_t kb, const double* Tb,
                     const double* pb, double* wa, double* wb);

// A scene's shapes for a batch of configurations. frames (f, n, 16) holds edges, frame-major: a
// link's pose in its robot's base is its parent row's pose times its edge (rows parents first).
// Shape i's world pose in configuration c is left_i @ link[frame_of_i] @ right_i, or right_i alone
// where frame_of_i is -1 (a static shape).
// distances: d (n, p) for every pair and, when W is not null, witnesses W (n, p, 6);
// any_within: one flag per configuration (a pair with d <= margin; bounding spheres first, early
// exit); least: the least distance per configuration with its pair and witnesses (pairs whose
// bounding spheres are farther apart than the best so far are skipped).
struct Scene {
  const double* frames;
  const int64_t* frame_parent;  // (f): row i's pose is frames[frame_parent[i]]'s pose @ its edge (-1: the edge alone)
  int64_t f;
  int64_t n;
  int64_t g;
  const int64_t* frame_of;
  const double* left;
  const double* right;
  const int64_t* kinds;
  const double* params;
  const double* bound;  // bounding-sphere radius per shape (infinite for a half-space)
  const int64_t* pairs;
  int64_t p;
};

// The g world poses of configuration c into P (g, 16); L (f, 16) is scratch for the link poses.
void world_poses(const Scene& s, int64_t c, double* P, double* L);

void distances(const Scene& s, int64_t begin, int64_t end, double* d, double* W);
void any_within(const Scene& s, int64_t begin, int64_t end, double margin, bool* hit);
void least(const Scene& s, int64_t begin, int64_t end, double* d, int64_t* pair, double* W);

// The same on world poses already computed, P (n, g, 16) (the frames of s are not read):
// configuration c's answers at row c of the outputs.
void distances_at(const Scene& s, const double* P, int64_t n, double* d, double* W);
// Whether some pair of s is within margin in the configuration whose world poses are P (g, 16).
bool any_within_one(const Scene& s, const double* P, double margin);
// Whether pair k alone is within margin there (its bounding spheres not consulted).
bool pair_within(const Scene& s, const double* P, int64_t k, double margin);
void least_at(const Scene& s, const double* P, int64_t n, double* d, int64_t* pair, double* W);

}  // namespace collision
}  // namespace fk
