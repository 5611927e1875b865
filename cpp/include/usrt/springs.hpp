// Extension-spring design (MODEL.md section 6).
#pragma once

#include <vector>

#include "usrt/parameters.hpp"

namespace usrt {

// Zero-actuation stiffnesses: at q = 0, T = 0 every pitch row vanishes,
// rho_i^T M_ex,i = -rho_i^T M_grv,i (the yaw rows vanish by symmetry). Closed form,
// linear in k; the k_ex of params are ignored. Throws std::invalid_argument when the
// spring geometry makes a joint's stiffness undetermined.
std::vector<double> zero_actuation_stiffness(const Parameters& params);

}  // namespace usrt
