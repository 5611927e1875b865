// The residual path allocates nothing: the pipeline's stages, the loads, the DAE residual
// and the cable targets that IDA evaluates at every Newton iteration. malloc and its kin
// are interposed here (glibc's __libc_* do the work) and counted while `counting` is on;
// operator new and Eigen's dynamic matrices both come through them.
#include <gtest/gtest.h>

#include <cerrno>
#include <cstddef>

#include "fixture.hpp"
#include "usrt/base_motion.hpp"
#include "usrt/dynamics.hpp"
#include "usrt/elastic_plant.hpp"
#include "usrt/forward.hpp"
#include "usrt/trajectory.hpp"

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}

namespace {
bool counting = false;
long allocations = 0;
}  // namespace

extern "C" {
void* malloc(std::size_t n) {
  allocations += counting;
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  allocations += counting;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  allocations += counting;
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  allocations += counting;
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** p, std::size_t alignment, std::size_t n) {
  allocations += counting;
  *p = __libc_memalign(alignment, n);
  return *p ? 0 : ENOMEM;
}
void free(void* p) { __libc_free(p); }
}

namespace usrt {
namespace {

// allocations made by f, run twice (the first may size what it keeps)
template <class F>
long allocations_of(F f) {
  f();
  allocations = 0;
  counting = true;
  f();
  counting = false;
  return allocations;
}

// the frictionless cables and those with friction in the holes (cable_friction.hpp)
std::vector<Parameters> without_and_with_cable_friction() {
  Parameters with_friction;
  with_friction.mu_cable = 0.15;
  return {Parameters(), with_friction};
}

TEST(NoAllocation, CountingSeesAllocations) {
  EXPECT_GT(allocations_of([] { VectorX x = VectorX::Random(40); EXPECT_TRUE(x.allFinite()); }), 0);
}

TEST(NoAllocation, PipelineAndLoads) {
  for (const Parameters& p : without_and_with_cable_friction()) {
    const TailModel m{p};
    TailData d(m);
    std::mt19937 rng(3);
    const VectorX q = test::random_q(rng, m.nq, 0.8), qd = test::random_q(rng, m.nq, 3.0),
                  qdd = test::random_q(rng, m.nq, 30.0);
    const MatrixX T = MatrixX::Constant(3, 2, 2.0);
    VectorX rows(m.nq);
    MatrixX K(m.nq, m.nq);
    EXPECT_EQ(allocations_of([&] { joint_equations(m, d, q, qd, qdd, T, rows); }), 0);
    EXPECT_EQ(allocations_of([&] { static_forces(m, d, q, T, rows, nullptr); }), 0);
    EXPECT_EQ(allocations_of([&] { static_forces(m, d, q, T, rows, &K); }), 0);
  }
}

TEST(NoAllocation, DaeResidualAndTargets) {
  for (const Parameters& p : without_and_with_cable_friction()) {
    const TailModel m{p};
    DaeModel dae(m);
    std::mt19937 rng(5);
    const int n = dae.size(), nq = m.nq;
    VectorX y(n), yp(n), F(n);
    y << test::random_q(rng, nq, 0.5), test::random_q(rng, nq, 2.0), test::random_q(rng, 6, 5.0);
    yp << test::random_q(rng, nq, 2.0), test::random_q(rng, nq, 20.0), VectorX::Zero(6);
    const VectorX t = VectorX::LinSpaced(11, 0.0, 0.5);
    MatrixX q_des(11, nq);
    for (int s = 0; s < 11; ++s) q_des.row(s) = (0.2 * std::cos(6.0 * t[s])) * VectorX::Ones(nq).transpose();
    const Trajectory trajectory = Trajectory::joint_angles(t, q_des);
    TailData scratch(m);
    CableTargets targets;
    for (const TautSets& taut : {TautSets{0b011, 0b110}, TautSets{0b001, 0b000}, TautSets{0, 0}}) {
      EXPECT_EQ(allocations_of([&] {
                  trajectory.cable_targets(m, scratch, 0.123, targets);
                  dae.residual(&targets, taut, y, yp, F);
                }),
                0)
          << taut[0] << "," << taut[1];
    }
  }
}

TEST(NoAllocation, MovingBaseAndFloatingBody) {
  // IDA's residual on a prescribed base (its pose evaluated at each time) and on a body
  const TailModel m{Parameters()};
  DaeModel dae(m);
  std::mt19937 rng(7);
  const VectorX t = VectorX::LinSpaced(21, 0.0, 1.0);
  MatrixX x(21, 3), rpy(21, 3);
  for (int s = 0; s < 21; ++s) {
    x.row(s) << 0.01 * std::sin(5.0 * t[s]), 0.0, 0.02 * t[s] * t[s];
    rpy.row(s) << 0.3 * std::sin(3.0 * t[s]), 0.1 * t[s], 0.0;
  }
  const BaseMotion base(t, x, BaseMotion::quaternions_from_rpy(rpy));
  const TautSets passive{0, 0};
  VectorX y(dae.size()), yp(dae.size()), F(dae.size());
  y << test::random_q(rng, m.nq, 0.5), test::random_q(rng, m.nq, 2.0), VectorX::Zero(6);
  yp << test::random_q(rng, m.nq, 2.0), test::random_q(rng, m.nq, 20.0), VectorX::Zero(6);
  EXPECT_EQ(allocations_of([&] {
              dae.set_base(base.state(m, 0.4567));
              dae.residual(nullptr, passive, y, yp, F);
            }),
            0);
  Body body;
  body.mass = 4.0;
  body.inertia = Eigen::Vector3d(0.07, 0.06, 0.02).asDiagonal();
  dae.set_body(&body);
  const int n = dae.size();
  VectorX yb = VectorX::Zero(n), ypb = VectorX::Zero(n), Fb(n);
  yb.head(y.size()) = y;
  ypb.head(yp.size()) = yp;
  yb[y.size()] = 1.0;  // the identity quaternion
  EXPECT_EQ(allocations_of([&] { dae.residual(nullptr, passive, yb, ypb, Fb); }), 0);
}

TEST(NoAllocation, PlantResidual) {
  const TailModel m{Parameters()};
  ElasticCablePlant plant(m);
  std::mt19937 rng(9);
  const VectorX q = test::random_q(rng, m.nq, 0.3);
  const MatrixX u = test::displacements(m, q);
  plant.reset(0.0, q, VectorX::Zero(m.nq), u);
  VectorX knots(2);
  knots << 0.0, 0.01;
  MatrixX uu(2, 6);
  uu.row(0) = uu.row(1) = Eigen::Map<const MatrixX>(u.data(), 1, 6);
  plant.advance(0.01, knots, uu);
  const int n = plant.dae_size();
  VectorX y(n), yp = VectorX::Zero(n), F(n);
  y << plant.q(), plant.v(), Eigen::Map<const VectorX>(plant.tensions().data(), 6);
  EXPECT_EQ(allocations_of([&] { plant.residual(0.005, y, yp, F); }), 0);
}

}  // namespace
}  // namespace usrt
