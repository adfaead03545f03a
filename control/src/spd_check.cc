// The weights' SPD check (spd_check.h), moved out of controller_config.cc
// unchanged.
#include "spd_check.h"

#include <limits>

#include <Eigen/Cholesky>

#include "trms/io.h"
#include "trms/model.h"
#include "trms/symmetric_eigen.h"

namespace trms::control_detail {

namespace {

// The smallest eigenvalue of the symmetric M, by the library's one
// instantiation of Eigen's solver (trms/symmetric_eigen.h): instantiating it
// here for each size took this unit 9.6 s to compile. A configuration check,
// once per load.
double SmallestEigenvalue(const Eigen::MatrixXd& M) {
  const SymmetricEigen e = SymmetricEigenDecomposition(M);
  return e.ok && e.values.size() > 0 ? e.values(0) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

template <int N>
bool IsSpd(const Eigen::Matrix<double, N, N>& M, std::string* why) {
  const double scale = M.cwiseAbs().maxCoeff();
  if (!((M - M.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * scale)) {
    if (why) *why = "not symmetric";
    return false;
  }
  const double lmin = SmallestEigenvalue(M);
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
