#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "usrt/parameters.hpp"

using usrt::Parameters;

namespace {
std::string error_of(const Parameters& p) {
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Parameters, DefaultsAreTheSpec) {
  const Parameters p;
  EXPECT_NO_THROW(p.validate());
  EXPECT_EQ(p.n_links(), 6);
  EXPECT_EQ(p.n_segments(), 2);
  EXPECT_NEAR(p.k_cp[0], 2.829, 5e-4);  // 2 E G I_w / (pi n r (E + 2G))
  EXPECT_NEAR(p.beta_lim, 35.0 * M_PI / 180.0, 1e-15);
  EXPECT_DOUBLE_EQ(p.k_ex[0], 700.8);
  EXPECT_DOUBLE_EQ(p.k_ex[5], 0.0);
  EXPECT_DOUBLE_EQ(p.inertia[3][2], 28.548e-6);
  EXPECT_DOUBLE_EQ(p.p1.z(), 0.005);
}

TEST(Parameters, BadValuesNameTheField) {
  Parameters p;
  p.mass[2] = -1.0;
  EXPECT_NE(error_of(p).find("mass[2]"), std::string::npos) << error_of(p);
  p = Parameters();
  p.k_ex.pop_back();
  EXPECT_NE(error_of(p).find("k_ex"), std::string::npos) << error_of(p);
  p = Parameters();
  p.beta_lim = 2.0;
  EXPECT_NE(error_of(p).find("beta_lim"), std::string::npos);
  p = Parameters();
  p.r_hl = NAN;
  EXPECT_NE(error_of(p).find("r_hl"), std::string::npos);
  p = Parameters();
  p.tie_off = {4, 3};
  EXPECT_NE(error_of(p).find("tie_off[1]"), std::string::npos);
  p = Parameters();
  p.inertia[0][1] = 0.0;
  EXPECT_NE(error_of(p).find("inertia[0][1]"), std::string::npos);
}
