// The eigendecomposition of a symmetric matrix, compiled once in the library.
// Eigen's SelfAdjointEigenSolver<MatrixXd> costs each translation unit that
// instantiates it ~4 s of compile (measured, g++ 12 -O3); the fit's analysis,
// the offsets' profile, CMA-ES and the plant sampler share this one. The
// result is Eigen's, bit for bit.
#pragma once

#include <Eigen/Core>

namespace trms {

struct SymmetricEigen {
  Eigen::VectorXd values;   // ascending
  Eigen::MatrixXd vectors;  // orthonormal columns, in the order of `values`
  bool ok = false;          // Eigen converged (info() == Success)
};

// Of the symmetric S (its lower triangle is read).
SymmetricEigen SymmetricEigenDecomposition(const Eigen::MatrixXd& S);

}  // namespace trms
