// The symmetric-positive-definite check of the controller's weights Q and R
// (controller_config.cc), in a unit of its own (spd_check.cc, explicit
// instantiations for kNx and kNu; the smallest eigenvalue from LAPACK).
// Not installed.
#pragma once

#include <string>

#include <Eigen/Core>

namespace trms::control_detail {

// Symmetric (relative 1e-12) and positive definite; on failure `why` says which.
template <int N>
bool IsSpd(const Eigen::Matrix<double, N, N>& M, std::string* why);

extern template bool IsSpd<6>(const Eigen::Matrix<double, 6, 6>&, std::string*);
extern template bool IsSpd<2>(const Eigen::Matrix<double, 2, 2>&, std::string*);

}  // namespace trms::control_detail
