// The tests' independent spectra, from LAPACK (Debian's liblapack3, the
// Fortran interface), compiled once in spectra.cc and linked into the
// identify and control test binaries. Eigen's EigenSolver,
// SelfAdjointEigenSolver and JacobiSVD cost each test unit that
// instantiates them 5-10 s of compile (issue 11's build).
#pragma once

#include <Eigen/Core>

namespace trms::testing {

// The eigenvalues of the square A (DGEES, no Schur vectors; LAPACK's order).
Eigen::VectorXcd Eigenvalues(const Eigen::MatrixXd& A);
// The eigenvalues of the symmetric S (its lower triangle), ascending (DSYEV).
Eigen::VectorXd SymmetricEigenvalues(const Eigen::MatrixXd& S);
// The singular values of M, descending (DGESVD).
Eigen::VectorXd SingularValues(const Eigen::MatrixXd& M);

}  // namespace trms::testing
