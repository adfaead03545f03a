// The one instantiation of Eigen's SelfAdjointEigenSolver<MatrixXd>
// (symmetric_eigen.h).
#include "trms/symmetric_eigen.h"

#include <Eigen/Eigenvalues>

namespace trms {

SymmetricEigen SymmetricEigenDecomposition(const Eigen::MatrixXd& S) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S);
  SymmetricEigen out;
  out.ok = es.info() == Eigen::Success;
  out.values = es.eigenvalues();
  out.vectors = es.eigenvectors();
  return out;
}

}  // namespace trms
