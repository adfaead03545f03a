// The weights' SPD check (spd_check.h), moved out of controller_config.cc
// unchanged.
#include "spd_check.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "trms/io.h"
#include "trms/model.h"

namespace trms::control_detail {

template <int N>
bool IsSpd(const Eigen::Matrix<double, N, N>& M, std::string* why) {
  const double scale = M.cwiseAbs().maxCoeff();
  if (!((M - M.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * scale)) {
    if (why) *why = "not symmetric";
    return false;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(M);
  const double lmin = eig.eigenvalues().minCoeff();
  if (!(lmin > 0) || Eigen::LLT<Eigen::Matrix<double, N, N>>(M).info() != Eigen::Success) {
    if (why) *why = "not positive definite (smallest eigenvalue " + FormatDouble(lmin) + ")";
    return false;
  }
  return true;
}

static_assert(kNx == 6 && kNu == 2, "spd_check.h instantiates IsSpd for the state and input sizes");
template bool IsSpd<kNx>(const Eigen::Matrix<double, kNx, kNx>&, std::string*);
template bool IsSpd<kNu>(const Eigen::Matrix<double, kNu, kNu>&, std::string*);

}  // namespace trms::control_detail
