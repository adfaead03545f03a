// The tests' spectra from LAPACK (spectra.h).
#include "spectra.h"

#include <algorithm>
#include <cstddef>
#include <vector>

#include <gtest/gtest.h>

// The LAPACK routines, as the library declares them (gfortran's conventions).
#include "../control/src/lapack.h"

namespace trms::testing {

using Eigen::MatrixXd;

Eigen::VectorXcd Eigenvalues(const MatrixXd& A) {
  const int n = static_cast<int>(A.rows());
  MatrixXd a = A;
  Eigen::VectorXd wr(n), wi(n);
  const int lwork = std::max(1, 3 * n);
  std::vector<double> work(lwork);
  std::vector<int> bwork(std::max(1, n));
  int sdim = 0, info = 0;
  dgees_("N", "N", nullptr, &n, a.data(), &n, &sdim, wr.data(), wi.data(), nullptr, &n,
         work.data(), &lwork, bwork.data(), &info, 1, 1);
  EXPECT_EQ(info, 0) << "DGEES";
  Eigen::VectorXcd ev(n);
  for (int i = 0; i < n; ++i) ev(i) = {wr(i), wi(i)};
  return ev;
}

Eigen::VectorXd SymmetricEigenvalues(const MatrixXd& S) {
  const int n = static_cast<int>(S.rows());
  MatrixXd a = S;
  Eigen::VectorXd w(n);
  const int lwork = std::max(1, 3 * n);
  std::vector<double> work(lwork);
  int info = 0;
  dsyev_("N", "L", &n, a.data(), &n, w.data(), work.data(), &lwork, &info, 1, 1);
  EXPECT_EQ(info, 0) << "DSYEV";
  return w;
}

Eigen::VectorXd SingularValues(const MatrixXd& M) {
  const int m = static_cast<int>(M.rows()), n = static_cast<int>(M.cols());
  MatrixXd a = M;
  Eigen::VectorXd s(std::min(m, n));
  const int lwork = std::max(1, 5 * std::max(m, n));
  std::vector<double> work(lwork);
  int info = 0, one = 1;
  dgesvd_("N", "N", &m, &n, a.data(), &m, s.data(), nullptr, &one, nullptr, &one, work.data(),
          &lwork, &info, 1, 1);
  EXPECT_EQ(info, 0) << "DGESVD";
  return s;
}

}  // namespace trms::testing
