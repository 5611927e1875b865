// The engine's serial-vector and dense-matrix kernels against SUNDIALS' own, operation by
// operation, on random data, with outputs aliasing inputs where the API allows it.
#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <vector>

#include "usrt/serial_kernels.hpp"
#include "usrt/sundials_version.hpp"

using namespace usrt;

namespace {

class Kernels : public ::testing::Test {
 protected:
  static constexpr int kLength = 37;  // odd, so vectorised loops have a remainder
  static constexpr int kVectors = 6;

  void SetUp() override {
    ASSERT_EQ(SUNContext_Create(sun::no_communicator, &ctx_), 0);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-2.0, 2.0);
    for (int side = 0; side < 2; ++side)
      for (int i = 0; i < kVectors; ++i) {
        N_Vector v = N_VNew_Serial(kLength, ctx_);
        if (side == 1) install_serial_kernels(v);
        else N_VEnableFusedOps_Serial(v, SUNTRUE);
        vec_[side].push_back(v);
      }
    for (int i = 0; i < kVectors; ++i)
      for (int j = 0; j < kLength; ++j) {
        const double x = (i == 2 ? 0.5 + std::abs(u(rng)) : u(rng));  // vector 2 stays away from 0
        NV_Ith_S(vec_[0][i], j) = NV_Ith_S(vec_[1][i], j) = x;
      }
  }
  void TearDown() override {
    for (auto& side : vec_)
      for (N_Vector v : side) N_VDestroy(v);
    SUNContext_Free(&ctx_);
  }
  // runs op on SUNDIALS' vectors and on the engine's, then compares every vector
  void same(const std::function<void(std::vector<N_Vector>&)>& op, const char* name) {
    op(vec_[0]);
    op(vec_[1]);
    for (int i = 0; i < kVectors; ++i)
      for (int j = 0; j < kLength; ++j)
        ASSERT_NEAR(NV_Ith_S(vec_[1][i], j), NV_Ith_S(vec_[0][i], j), 1e-14) << name << ", vector " << i;
  }
  void same_value(const std::function<double(std::vector<N_Vector>&)>& op, const char* name) {
    EXPECT_NEAR(op(vec_[1]), op(vec_[0]), 1e-13) << name;
  }

  SUNContext ctx_ = nullptr;
  std::vector<N_Vector> vec_[2];
};

}  // namespace

TEST_F(Kernels, ElementwiseOperationsMatch) {
  same([](auto& v) { N_VLinearSum(0.3, v[0], -1.7, v[1], v[3]); }, "linear sum");
  same([](auto& v) { N_VLinearSum(2.0, v[3], 0.5, v[1], v[3]); }, "linear sum, aliased");
  same([](auto& v) { N_VConst(0.25, v[4]); }, "const");
  same([](auto& v) { N_VProd(v[0], v[1], v[5]); }, "prod");
  same([](auto& v) { N_VDiv(v[0], v[2], v[5]); }, "div");
  same([](auto& v) { N_VScale(-3.0, v[1], v[1]); }, "scale, aliased");
  same([](auto& v) { N_VAbs(v[0], v[4]); }, "abs");
  same([](auto& v) { N_VInv(v[2], v[5]); }, "inv");
  same([](auto& v) { N_VAddConst(v[1], 0.125, v[4]); }, "add const");
}

TEST_F(Kernels, ReductionsMatch) {
  same_value([](auto& v) { return N_VDotProd(v[0], v[1]); }, "dot");
  same_value([](auto& v) { return N_VMaxNorm(v[1]); }, "max norm");
  same_value([](auto& v) { return N_VWrmsNorm(v[0], v[1]); }, "wrms");
  same_value([](auto& v) { return N_VWrmsNormMask(v[0], v[1], v[3]); }, "wrms mask");
  same_value([](auto& v) { return N_VMin(v[0]); }, "min");
  same_value([](auto& v) { return N_VWSqrSumLocal(v[0], v[1]); }, "weighted square sum");
  same_value([](auto& v) { return N_VWSqrSumMaskLocal(v[0], v[1], v[3]); }, "masked weighted square sum");
}

TEST_F(Kernels, FusedOperationsMatch) {
  double c[] = {0.5, -1.25, 2.0, 0.75, -0.3};
  same([&](auto& v) { N_VLinearCombination(5, c, v.data(), v[5]); }, "linear combination");
  same([&](auto& v) { N_VLinearCombination(4, c, v.data(), v[0]); }, "linear combination into X[0]");
  same([&](auto& v) {
    N_Vector X[] = {v[3], v[1]};
    double one[] = {1.0, 0.5};
    N_VLinearCombination(2, one, X, v[3]);
  }, "linear combination into X[0] with c[0] = 1");
  same([&](auto& v) {
    N_Vector Y[] = {v[1], v[2]}, Z[] = {v[4], v[2]};
    N_VScaleAddMulti(2, c, v[0], Y, Z);
  }, "scale add multi");
  same([&](auto& v) {
    N_Vector X[] = {v[0], v[1]}, Y[] = {v[2], v[3]}, Z[] = {v[4], v[5]};
    N_VLinearSumVectorArray(2, 0.5, X, -2.0, Y, Z);
  }, "linear sum array");
  same([&](auto& v) {
    N_Vector X[] = {v[0], v[1]}, Z[] = {v[4], v[1]};
    N_VScaleVectorArray(2, c, X, Z);
  }, "scale array");
  same([&](auto& v) {
    N_Vector Z[] = {v[4], v[5]};
    N_VConstVectorArray(2, -0.5, Z);
  }, "const array");
  double a[2], b[2];
  N_Vector X0[] = {vec_[0][0], vec_[0][1]}, W0[] = {vec_[0][2], vec_[0][3]};
  N_Vector X1[] = {vec_[1][0], vec_[1][1]}, W1[] = {vec_[1][2], vec_[1][3]};
  N_VWrmsNormVectorArray(2, X0, W0, a);
  N_VWrmsNormVectorArray(2, X1, W1, b);
  EXPECT_NEAR(a[0], b[0], 1e-14);
  EXPECT_NEAR(a[1], b[1], 1e-14);
  N_VWrmsNormMaskVectorArray(2, X0, W0, vec_[0][4], a);
  N_VWrmsNormMaskVectorArray(2, X1, W1, vec_[1][4], b);
  EXPECT_NEAR(a[0], b[0], 1e-14);
  EXPECT_NEAR(a[1], b[1], 1e-14);
  double d0[3], d1[3];
  N_Vector Y0[] = {vec_[0][1], vec_[0][2], vec_[0][3]}, Y1[] = {vec_[1][1], vec_[1][2], vec_[1][3]};
  N_VDotProdMulti(3, vec_[0][0], Y0, d0);
  N_VDotProdMulti(3, vec_[1][0], Y1, d1);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(d0[i], d1[i], 1e-13);
}

TEST_F(Kernels, ClonesInheritTheKernelsAndDenseZeroClears) {
  N_Vector c = N_VClone(vec_[1][0]);
  EXPECT_EQ(c->ops->nvlinearcombination, vec_[1][0]->ops->nvlinearcombination);
  EXPECT_NE(c->ops->nvlinearcombination, vec_[0][0]->ops->nvlinearcombination);
  N_VDestroy(c);
  SUNMatrix A = SUNDenseMatrix(4, 3, ctx_);
  for (int i = 0; i < 12; ++i) SM_DATA_D(A)[i] = i + 1.0;
  install_dense_zero(A);
  EXPECT_EQ(SUNMatZero(A), sun::success);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(SM_DATA_D(A)[i], 0.0);
  SUNMatDestroy(A);
}
