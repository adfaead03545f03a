// The tests' spectra from LAPACK (spectra.h).
#include "spectra.h"

#include <algorithm>
#include <cstddef>
#include <vector>

#include <gtest/gtest.h>

// gfortran's conventions (control/src/lapack.h): arguments by pointer,
// column-major arrays, a hidden length per CHARACTER argument.
extern "C" {
void dgees_(const char* jobvs, const char* sort, int (*select)(const double*, const double*),
            const int* n, double* a, const int* lda, int* sdim, double* wr, double* wi,
            double* vs, const int* ldvs, double* work, const int* lwork, int* bwork, int* info,
            std::size_t jobvs_len, std::size_t sort_len);
void dsyev_(const char* jobz, const char* uplo, const int* n, double* a, const int* lda, double* w,
            double* work, const int* lwork, int* info, std::size_t jobz_len, std::size_t uplo_len);
void dgesvd_(const char* jobu, const char* jobvt, const int* m, const int* n, double* a,
             const int* lda, double* s, double* u, const int* ldu, double* vt, const int* ldvt,
             double* work, const int* lwork, int* info, std::size_t jobu_len,
             std::size_t jobvt_len);
}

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
