// Engine timings without Python in the way: medians over repeated runs of the thread's CPU
// time (a neighbour's load on a shared machine does not count), in microseconds, printed as
// JSON for benchmarks/run.py.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <functional>
#include <random>
#include <vector>

#include "usrt/base_motion.hpp"
#include "usrt/body_wrench.hpp"
#include "usrt/cables.hpp"
#include "usrt/forward.hpp"
#include "usrt/inertia.hpp"
#include "usrt/kinematics.hpp"
#include "usrt/simulator.hpp"
#include "usrt/statics.hpp"
#include "usrt/task_statics.hpp"

using namespace usrt;
// the calling thread's CPU time as a std::chrono clock
struct Clock {
  using duration = std::chrono::nanoseconds;
  using rep = duration::rep;
  using period = duration::period;
  using time_point = std::chrono::time_point<Clock>;
  static constexpr bool is_steady = true;
  static time_point now() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return time_point(duration(static_cast<rep>(ts.tv_sec) * 1000000000 + ts.tv_nsec));
  }
};

namespace {

// median over `repeats` of the mean time of `inner` calls, microseconds
double median_us(const std::function<void()>& f, int inner, int repeats) {
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    for (int i = 0; i < inner; ++i) f();
    t.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / inner);
  }
  std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
  return t[t.size() / 2];
}

volatile double sink = 0;

// this process's CPU time, ms: what the neighbours on a shared machine do not move
double cpu_ms() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

int main() {
  const TailModel model{Parameters()};
  TailData data(model);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  VectorX q(model.nq), qd(model.nq), qdd(model.nq);
  for (int a = 0; a < model.nq; ++a) {
    q[a] = u(rng);
    qd[a] = 5 * u(rng);
    qdd[a] = 50 * u(rng);
  }
  // the tensions of a solved state, at its shape: the static solution at the random shape's
  // displacements, some cables slack (what the friction passes skip)
  MatrixX delta0(3, 2);
  forward_position(model, data, q);
  cable_displacements(model, data, delta0);
  const StaticResult solved = StaticSolver(model).solve(delta0);
  if (!solved.converged) {
    std::fprintf(stderr, "bench_engine: the static state did not solve: %s\n", solved.message.c_str());
    return 1;
  }
  q = solved.q;
  const MatrixX T = solved.T;
  VectorX rows(model.nq);
  MatrixX M(model.nq, model.nq);

  const double t_joint = median_us([&] { joint_equations(model, data, q, qd, qdd, T, rows); sink = rows[0]; }, 2000, 31);
  const double t_mass = median_us(
      [&] {
        forward_kinematics(model, data, q);
        mass_matrix(model, data, M);
        sink = M(0, 0);
      },
      2000, 31);

  // cable friction's share of one evaluation: the static residual (what the chord Newton
  // evaluates almost exclusively) and the joint equations, mu_cable = 0.15 against 0, the
  // cables sliding
  Parameters with_friction;
  with_friction.mu_cable = 0.15;
  const TailModel friction_model{with_friction};
  TailData friction_data(friction_model);
  MatrixX cable_rate(3, 2);
  cable_rate << 0.02, -0.01, -0.015, 0.03, 0.005, -0.02;
  VectorX forces(model.nq);
  const double t_static_forces =
      median_us([&] { static_forces(model, data, q, T, forces, nullptr, &cable_rate); sink = forces[0]; }, 5000, 31);
  const double t_static_forces_friction = median_us(
      [&] { static_forces(friction_model, friction_data, q, T, forces, nullptr, &cable_rate); sink = forces[0]; }, 5000,
      31);
  const double t_joint_friction = median_us(
      [&] { joint_equations(friction_model, friction_data, q, qd, qdd, T, rows); sink = rows[0]; }, 2000, 31);

  // reference sweep, 1 kHz
  const int steps = 501;
  MatrixX seq(steps, 6);
  for (int s = 0; s < steps; ++s) {
    VectorX qs = VectorX::Zero(model.nq);
    for (int i = 1; i <= model.n; ++i) qs[model.theta(i)] = 15.0 * M_PI / 180.0 * std::cos(M_PI * s / (steps - 1.0));
    forward_position(model, data, qs);
    MatrixX delta(3, 2);
    cable_displacements(model, data, delta);
    seq.row(s) = Eigen::Map<const VectorX>(delta.data(), 6).transpose();
  }
  StaticSolver solver(model);
  StaticTrajectory tr;
  const double t_sweep = median_us([&] { tr = solver.solve_trajectory(seq); }, 1, 21);

  // one warm solve: each step from the previous step's answer and pairs
  std::vector<double> warm;
  for (int rep = 0; rep < 5; ++rep)
    for (int s = 1; s < steps; ++s) {
      const VectorX q0 = tr.q.row(s - 1).transpose();
      MatrixX T0(3, 2);
      for (int c = 0; c < 6; ++c) T0(c % 3, c / 3) = tr.T(s - 1, c);
      const std::vector<int> f0{tr.taut(s - 1, 0), tr.taut(s - 1, 1)};
      const MatrixX d = Eigen::Map<const MatrixX>(seq.row(s).eval().data(), 3, 2);
      const auto t0 = Clock::now();
      const StaticResult r = solver.solve(d, &q0, &T0, &f0);
      warm.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
      sink = r.residual;
    }
  std::sort(warm.begin(), warm.end());
  double iterations = tr.iterations.cast<double>().mean();

  // inverse statics along examples/tip_circle.csv's circle (501 steps), the first step from
  // the solver's cold start; a warm step is the rest's mean
  MatrixX circle(steps, 3);
  for (int s = 0; s < steps; ++s) {
    const double a = 2 * M_PI * s / (steps - 1.0);
    circle.row(s) << 0.1 * std::cos(a), 0.1 * std::sin(a), 0.42;
  }
  TaskSolver task(model);
  TaskTrajectory circle_tr;
  const double t_circle = median_us([&] { circle_tr = task.solve_trajectory(TaskKind::tip, circle); }, 1, 11);
  const double t_first = median_us([&] { sink = task.solve_trajectory(TaskKind::tip, circle.topRows(1)).residual[0]; },
                                   1, 11);
  const double t_task_step = (t_circle - t_first) / (steps - 1);

  // the body wrench: in statics from the solved kinematics (the solver's last evaluation);
  // at a dynamic output, the pass the simulator's record makes now against the one it made
  // before (joint trig and displacements only)
  forward_kinematics(model, data, q);
  const double t_static_wrench = median_us([&] { sink = static_body_wrench(model, data)[0]; }, 20000, 31);
  MatrixX delta(3, 2);
  const double t_output_before = median_us(
      [&] {
        joint_trig(model, data, q);
        cable_displacements_from_trig(model, data, delta);
        sink = delta(0, 0);
      },
      5000, 31);
  const double t_output_now = median_us(
      [&] {
        forward_kinematics(model, data, q);
        cable_displacements_from_trig(model, data, delta);
        forward_velocity(model, data, qd);
        forward_acceleration(model, data, qdd);
        sink = delta(0, 0) + body_wrench(model, data)[0];
      },
      5000, 31);

  // the dynamic sweep on the fixed base and on a trotting one (1 cm heave and 3 degrees of
  // roll at 2 Hz, sampled with the trajectory at 1 kHz), alternated, on CPU time: the medians
  // and the median of the pairs' ratios
  VectorX ts = VectorX::LinSpaced(steps, 0.0, 0.5);
  MatrixX q_des = MatrixX::Zero(steps, model.nq), base_x(steps, 3), base_rpy = MatrixX::Zero(steps, 3);
  for (int s = 0; s < steps; ++s) {
    for (int i = 1; i <= model.n; ++i) q_des(s, model.theta(i)) = 15.0 * M_PI / 180.0 * std::cos(M_PI * ts[s] / 0.5);
    base_x.row(s) << 0.01 * std::sin(4 * M_PI * ts[s]), 0.0, 0.0;
    base_rpy(s, 0) = 3.0 * M_PI / 180.0 * std::sin(4 * M_PI * ts[s] + 0.3);
  }
  const Trajectory sweep = Trajectory::joint_angles(ts, q_des);
  const BaseMotion trot(ts, base_x, BaseMotion::quaternions_from_rpy(base_rpy));
  Mount on_trot;
  on_trot.base = &trot;
  std::vector<double> fixed_ms, trot_ms, trot_ratio;
  SimulationResult fixed_run, trot_run;
  for (int r = 0; r < 15; ++r) {
    Simulator sim(model);
    double t0 = cpu_ms();
    fixed_run = sim.simulate(sweep, ts);
    fixed_ms.push_back(cpu_ms() - t0);
    Simulator fresh(model);
    t0 = cpu_ms();
    trot_run = fresh.simulate(sweep, ts, nullptr, nullptr, on_trot);
    trot_ms.push_back(cpu_ms() - t0);
    trot_ratio.push_back(trot_ms.back() / fixed_ms.back());
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };

  std::printf(
      "{\"joint_equations_us\": %.3f, \"mass_matrix_us\": %.3f, \"warm_static_solve_us_median\": %.3f, "
      "\"warm_static_solve_us_p90\": %.3f, \"sweep_501_steps_ms\": %.3f, \"sweep_mean_newton_iterations\": %.3f, "
      "\"sweep_failed_steps\": %d, \"tip_circle_501_steps_ms\": %.3f, \"tip_circle_first_step_ms\": %.3f, "
      "\"warm_task_step_us\": %.3f, \"tip_circle_failed_steps\": %d, \"tip_circle_mean_iterations\": %.3f, "
      "\"static_body_wrench_us\": %.4f, \"output_pass_before_us\": %.4f, "
      "\"output_pass_us\": %.4f, \"dynamic_sweep_ms\": %.3f, \"dynamic_sweep_steps\": %ld, "
      "\"dynamic_sweep_outputs\": %d, \"trot_sweep_ms\": %.3f, \"trot_sweep_steps\": %ld, "
      "\"trot_ratio_median\": %.3f, \"static_forces_us\": %.3f, \"static_forces_friction_us\": %.3f, "
      "\"joint_equations_friction_us\": %.3f}\n",
      t_joint, t_mass, warm[warm.size() / 2], warm[warm.size() * 9 / 10], t_sweep / 1000.0, iterations,
      tr.failed_steps, t_circle / 1000.0, t_first / 1000.0, t_task_step, circle_tr.failed_steps,
      circle_tr.iterations.cast<double>().mean(), t_static_wrench, t_output_before, t_output_now, median(fixed_ms),
      fixed_run.stats.steps, steps, median(trot_ms), trot_run.stats.steps, median(trot_ratio), t_static_forces,
      t_static_forces_friction, t_joint_friction);
  return 0;
}
