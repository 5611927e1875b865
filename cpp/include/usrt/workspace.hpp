// The workspace (docs/model.md section 9): the static shapes the cables reach with every joint within
// its stop, beta_i <= beta_lim, sampled over the cable displacements. A ray of displacements is
// those of a commanded shape -- each segment's joints bent alike, by s a_k in a direction psi_k
// -- scaled by s from the straight tail's (s = 0) until a joint of the static shape reaches its
// stop (bisection on s). Its points are the static shapes at s* j / m, j = 1..m; the last one
// has a joint at beta_lim: a point of the boundary of the displacements the stops allow, whose
// tips hold the boundary of the reachable tips. The rays' directions (psi_k, the shares a_k)
// follow a Halton sequence, so a sample is the same on every machine.
#pragma once

#include <vector>

#include "usrt/model.hpp"
#include "usrt/statics.hpp"

namespace usrt {

struct WorkspaceSample {
  VectorX q;            // nq, rad
  MatrixX T;            // 3 x n_segments, N
  MatrixX delta;        // 3 x n_segments, m: the commanded displacements (the followers' paid out beyond the shape's)
  TautSets taut;
  Eigen::Vector3d tip;  // d_n, m
  int stop = 0;         // the joint (1..n) at its stop on a boundary point, else 0
  int ray = 0;          // the ray it lies on
};

// rays: how many; points_per_ray: m. A ray whose static solve fails ends there, without its
// boundary point. The unloaded shape comes first (ray -1).
std::vector<WorkspaceSample> sample_workspace(const TailModel& model, StaticSolver& statics, int rays,
                                              int points_per_ray);

}  // namespace usrt
