// The Newton linear solver against Eigen's full LU: on matrices with the kinematic rows
// (eliminated), on matrices without them (factored whole), and at a zero pivot.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "usrt/dense_lu.hpp"
#include "usrt/ida_integrator.hpp"
#include "usrt/newton_linear_solver.hpp"
#include "usrt/sundials_version.hpp"

using namespace usrt;

namespace {

class NewtonSolver : public ::testing::Test {
 protected:
  static constexpr int kN = 31, kKinematic = 12;  // an odd rest (7) next to q and v

  void SetUp() override {
    ASSERT_EQ(SUNContext_Create(sun::no_communicator, &ctx_), 0);
    A_ = SUNDenseMatrix(kN, kN, ctx_);
    x_ = N_VNew_Serial(kN, ctx_);
    b_ = N_VNew_Serial(kN, ctx_);
    LS_ = newton_linear_solver(kN, kKinematic, ctx_);
    ASSERT_NE(LS_, nullptr);
  }
  void TearDown() override {
    SUNLinSolFree(LS_);
    N_VDestroy(b_);
    N_VDestroy(x_);
    SUNMatDestroy(A_);
    SUNContext_Free(&ctx_);
  }
  // a well-conditioned random matrix; with `kinematic`, rows i < 12 are cj e_i - e_(12+i)
  Eigen::MatrixXd random_matrix(bool kinematic, double cj, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Eigen::MatrixXd a(kN, kN);
    for (int j = 0; j < kN; ++j)
      for (int i = 0; i < kN; ++i) a(i, j) = u(rng) + (i == j ? 4.0 : 0.0);
    if (kinematic) {
      a.topRows(kKinematic).setZero();
      for (int i = 0; i < kKinematic; ++i) a(i, i) = cj, a(i, kKinematic + i) = -1.0;
    }
    return a;
  }
  // x from the solver for A and a random b, with b aliased to x when `alias`
  Eigen::VectorXd solve(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, bool alias = false) {
    Eigen::Map<Eigen::MatrixXd>(SUNDenseMatrix_Data(A_), kN, kN) = a;
    EXPECT_EQ(SUNLinSolSetup(LS_, A_), sun::success);
    Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(b_), kN) = b;
    N_Vector out = alias ? b_ : x_;
    EXPECT_EQ(SUNLinSolSolve(LS_, A_, out, b_, 0.0), sun::success);
    return Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(out), kN);
  }

  SUNContext ctx_ = nullptr;
  SUNMatrix A_ = nullptr;
  N_Vector x_ = nullptr, b_ = nullptr;
  SUNLinearSolver LS_ = nullptr;
};

TEST_F(NewtonSolver, EliminatesTheKinematicRowsAndMatchesAFullLU) {
  for (double cj : {1.0, 3.7e2, 2.5e5}) {  // IDA's cj is 1/h-sized
    const Eigen::MatrixXd a = random_matrix(true, cj, 7);
    const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(kN, -1.0, 2.0).array().sin();
    const Eigen::VectorXd x = solve(a, b);
    EXPECT_TRUE(newton_linear_solver_reduced(LS_));
    const Eigen::VectorXd ref = a.partialPivLu().solve(b);
    EXPECT_LT((x - ref).norm(), 1e-12 * ref.norm()) << "cj " << cj;
    EXPECT_LT((a * x - b).norm(), 1e-12 * b.norm()) << "cj " << cj;
    EXPECT_LT((solve(a, b, true) - ref).norm(), 1e-12 * ref.norm()) << "aliased, cj " << cj;
  }
}

TEST_F(NewtonSolver, FactorsAMatrixWithoutKinematicRowsWhole) {
  Eigen::MatrixXd a = random_matrix(true, 50.0, 11);
  a(3, 20) = 1e-3;  // one stray entry in a kinematic row
  Eigen::MatrixXd unequal = random_matrix(true, 50.0, 12);
  unequal(5, 5) = 51.0;  // a different diagonal
  for (const Eigen::MatrixXd& m : {a, unequal, random_matrix(false, 0.0, 13)}) {
    const Eigen::VectorXd b = Eigen::VectorXd::Ones(kN);
    const Eigen::VectorXd x = solve(m, b);
    EXPECT_FALSE(newton_linear_solver_reduced(LS_));
    EXPECT_LT((m * x - b).norm(), 1e-12 * b.norm());
  }
}

TEST_F(NewtonSolver, ReportsAZeroPivot) {
  Eigen::MatrixXd a = random_matrix(true, 10.0, 17);
  a.row(kN - 1).setZero();  // a zero row below the kinematic ones
  Eigen::Map<Eigen::MatrixXd>(SUNDenseMatrix_Data(A_), kN, kN) = a;
  EXPECT_EQ(SUNLinSolSetup(LS_, A_), SUNLS_LUFACT_FAIL);
  EXPECT_NE(SUNLinSolLastFlag(LS_), 0);
}

TEST(DenseLu, SolvesEvenAndOddSizesLikeEigen) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n = 1; n <= 9; ++n) {
    Eigen::MatrixXd a(n, n);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) a(i, j) = u(rng);
    Eigen::VectorXd b(n);
    for (int i = 0; i < n; ++i) b[i] = u(rng);
    Eigen::MatrixXd lu = a;
    std::vector<int> piv(n);
    ASSERT_TRUE(dense_lu_factor(n, lu.data(), piv.data()));
    Eigen::VectorXd x = b;
    dense_lu_solve(n, lu.data(), piv.data(), x.data());
    const Eigen::VectorXd ref = a.partialPivLu().solve(b);
    EXPECT_LT((x - ref).norm(), 1e-10 * ref.norm()) << "n " << n;
  }
}

TEST(AllFinite, FindsNaNAndInfinityAnywhere) {
  std::vector<double> x(31, 1.5);
  EXPECT_TRUE(all_finite(x.data(), 31));
  for (int at : {0, 17, 27, 28, 30})  // in the unrolled part and in the remainder
    for (double bad : {std::nan(""), double(INFINITY), -double(INFINITY)}) {
      std::vector<double> y = x;
      y[at] = bad;
      EXPECT_FALSE(all_finite(y.data(), 31)) << at;
    }
  x[5] = 1e308;  // large but finite
  EXPECT_TRUE(all_finite(x.data(), 31));
}

}  // namespace
