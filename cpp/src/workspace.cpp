#include "usrt/workspace.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "usrt/cables.hpp"
#include "usrt/forward.hpp"
#include "usrt/kinematics.hpp"
#include "usrt/task_kinematics.hpp"

namespace usrt {

namespace {

// the radical inverse of i in base b: the i-th Halton coordinate
double halton(int i, int base) {
  double f = 1.0, x = 0.0;
  for (; i > 0; i /= base) {
    f /= base;
    x += f * (i % base);
  }
  return x;
}

constexpr int kPrimes[] = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37};

struct Ray {
  std::vector<double> psi, share;  // per segment
};

double largest_bend(const TailModel& model, const VectorX& q) {
  double beta = 0.0;
  for (int i = 1; i <= model.n; ++i)
    beta = std::max(beta, std::acos(std::clamp(std::cos(q[model.phi(i)]) * std::cos(q[model.theta(i)]), -1.0, 1.0)));
  return beta;
}

int joint_at_stop(const TailModel& model, const VectorX& q) {
  int joint = 0;
  double beta = -1.0;
  for (int i = 1; i <= model.n; ++i) {
    const double b = std::acos(std::clamp(std::cos(q[model.phi(i)]) * std::cos(q[model.theta(i)]), -1.0, 1.0));
    if (b > beta) {
      beta = b;
      joint = i;
    }
  }
  return joint;
}

}  // namespace

std::vector<WorkspaceSample> sample_workspace(const TailModel& model, StaticSolver& statics, int rays,
                                              int points_per_ray) {
  if (rays < 0) throw std::invalid_argument("rays: must be >= 0");
  if (points_per_ray < 1) throw std::invalid_argument("points_per_ray: must be >= 1");
  const int S = model.n_segments;
  if (2 * S > static_cast<int>(std::size(kPrimes)))
    throw std::invalid_argument("sample_workspace: at most " + std::to_string(std::size(kPrimes) / 2) + " segments");
  TailData data(model);
  std::vector<WorkspaceSample> out;
  auto record = [&](const StaticResult& r, const MatrixX& delta, int stop, int ray) {
    WorkspaceSample w;
    w.q = r.q;
    w.T = r.T;
    w.delta = delta;
    w.taut = r.taut;
    forward_kinematics(model, data, r.q);
    w.tip = tip_position(model, data);
    w.stop = stop;
    w.ray = ray;
    out.push_back(std::move(w));
  };
  const StaticResult rest = statics.solve_unloaded();
  if (rest.converged && largest_bend(model, rest.q) <= model.params.beta_lim) {
    forward_position(model, data, rest.q);
    MatrixX delta(kCablesPerSegment, S);
    cable_displacements(model, data, delta);
    StaticResult r = rest;
    r.T = MatrixX::Zero(kCablesPerSegment, S);
    r.taut.assign(S, 0);
    record(r, delta, 0, -1);
  }

  const double beta_lim = model.params.beta_lim;
  VectorX q_cmd(model.nq);
  MatrixX delta(kCablesPerSegment, S);
  // the commanded displacements at s along the ray
  auto command = [&](const Ray& ray, double s) {
    q_cmd.setZero();
    for (int k = 0; k < S; ++k) {
      const int first = k == 0 ? 1 : model.seg_end[k - 1] + 1;
      const double beta = s * ray.share[k];
      // (phi, theta) with cos phi cos theta = cos beta along psi (reachable.py's parametrisation)
      const double phi = std::atan(std::tan(beta) * std::cos(ray.psi[k]));
      const double theta = std::asin(std::sin(beta) * std::sin(ray.psi[k]));
      for (int i = first; i <= model.seg_end[k]; ++i) {
        q_cmd[model.phi(i)] = phi;
        q_cmd[model.theta(i)] = theta;
      }
    }
    forward_position(model, data, q_cmd);
    cable_displacements(model, data, delta);
    return delta;
  };
  for (int r = 0; r < rays; ++r) {
    Ray ray;
    double largest = 0.0;
    for (int k = 0; k < S; ++k) {
      ray.psi.push_back(2 * M_PI * halton(r + 1, kPrimes[2 * k]));
      ray.share.push_back(halton(r + 1, kPrimes[2 * k + 1]));
      largest = std::max(largest, ray.share.back());
    }
    for (double& a : ray.share) a /= largest;
    // walk out until a joint passes its stop, then bisect on s for beta_max = beta_lim
    const double ds = beta_lim / 6, s_max = 3 * beta_lim;
    StaticResult inside, outside;
    double s_in = 0.0, s_out = -1.0;
    inside = statics.solve(command(ray, 0.0));
    if (!inside.converged || largest_bend(model, inside.q) > beta_lim) continue;
    for (double s = ds; s <= s_max + 1e-12; s += ds) {
      const StaticResult step = statics.solve(command(ray, s), &inside.q, &inside.T, &inside.taut);
      if (!step.converged) break;
      if (largest_bend(model, step.q) > beta_lim) {
        outside = step;
        s_out = s;
        break;
      }
      inside = step;
      s_in = s;
    }
    if (s_out < 0) continue;  // no stop within reach of the ray (or a failed solve): no boundary point
    for (int it = 0; it < 60 && s_out - s_in > 1e-13; ++it) {
      const double s = 0.5 * (s_in + s_out);
      const StaticResult mid = statics.solve(command(ray, s), &inside.q, &inside.T, &inside.taut);
      if (!mid.converged) break;
      const double excess = largest_bend(model, mid.q) - beta_lim;
      if (excess > 0) {
        s_out = s;
      } else {
        inside = mid;
        s_in = s;
        if (excess > -1e-12) break;
      }
    }
    // the points along the ray, each from the last
    StaticResult warm = statics.solve(command(ray, 0.0));
    for (int j = 1; j <= points_per_ray; ++j) {
      const double s = s_in * j / points_per_ray;
      const MatrixX d = command(ray, s);
      const StaticResult p = j == points_per_ray ? inside : statics.solve(d, &warm.q, &warm.T, &warm.taut);
      if (!p.converged) break;
      record(p, d, j == points_per_ray ? joint_at_stop(model, p.q) : 0, r);
      warm = p;
    }
  }
  return out;
}

}  // namespace usrt
