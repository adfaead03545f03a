// The CARE tests' shared helpers (care_test_util.h).
#include "care_test_util.h"

#include <gtest/gtest.h>

namespace trms::testing {

using Eigen::MatrixXd;

// max |XA + A'X + Q - XB R^-1 B'X|, the quantity SciPy's test_solvers.py
// compares with zero (assert_array_almost_equal(res, 0, decimal)).
double MaxAbsResidual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                      const MatrixXd& X) {
  const MatrixXd out = X * B;
  const MatrixXd res = X * A + A.transpose() * X + Q - out * R.lu().solve(out.transpose());
  return res.cwiseAbs().maxCoeff();
}

MatrixXd RandomMatrix(std::mt19937_64& rng, int rows, int cols) {
  std::normal_distribution<double> normal(0.0, 1.0);
  MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) m(i, j) = normal(rng);
  }
  return m;
}

void ExpectStabilising(const CareResult& r, const MatrixXd& A, const MatrixXd& B) {
  ASSERT_EQ(r.status, CareStatus::kSuccess) << r.message;
  const MatrixXd Ac = A - B * r.K;
  const Eigen::VectorXcd ev = Eigenvalues(Ac);
  EXPECT_LT(ev.real().maxCoeff(), 0.0);
  EXPECT_EQ(r.closed_loop_eigenvalues.size(), A.rows());
  EXPECT_LT(r.closed_loop_eigenvalues.real().maxCoeff(), 0.0);
  EXPECT_EQ((r.X - r.X.transpose()).norm(), 0.0);  // returned exactly symmetric
}

Problem RandomProblem(std::mt19937_64& rng, int n, int m) {
  Problem p;
  p.A = RandomMatrix(rng, n, n);
  p.B = RandomMatrix(rng, n, m);
  const MatrixXd G = RandomMatrix(rng, n, n / 2 + 1);
  p.Q = G * G.transpose();
  const MatrixXd H = RandomMatrix(rng, m, m);
  p.R = H * H.transpose() + MatrixXd::Identity(m, m);
  return p;
}

TrmsProblem TrmsAt(const StateVector& x, const InputVector& u) {
  const Linearization lin = Linearize(NominalParameters(), x, u);
  EXPECT_TRUE(lin.ok);
  TrmsProblem t;
  t.A = lin.A;
  t.B = lin.B;
  t.Q = Eigen::Matrix<double, 6, 1>(200, 100, 10, 5, 1e-3, 1e-3).asDiagonal();
  t.R = Eigen::Vector2d(1e3, 2e3).asDiagonal();
  return t;
}

Embedded Embed(const MatrixXd& A1, const MatrixXd& B1, const MatrixXd& Q1, const MatrixXd& R1) {
  const int n1 = static_cast<int>(A1.rows()), no = 6 - n1;
  EXPECT_TRUE(n1 >= 1 && n1 <= 5 && A1.cols() == n1 && B1.rows() == n1 && B1.cols() == 1 &&
              Q1.rows() == n1 && Q1.cols() == n1 && R1.size() == 1);
  Embedded e;
  e.n1 = n1;
  MatrixXd Ao = MatrixXd::Zero(no, no);
  for (int i = 0; i < no; ++i) Ao(i, i) = -(i + 1.0);
  const MatrixXd Bo = MatrixXd::Ones(no, 1), Qo = MatrixXd::Identity(no, no);
  const MatrixXd Ro = MatrixXd::Identity(1, 1);
  e.A.setZero();
  e.B.setZero();
  e.Q.setZero();
  e.R.setZero();
  e.A.topLeftCorner(n1, n1) = A1;
  e.A.bottomRightCorner(no, no) = Ao;
  e.B.topLeftCorner(n1, 1) = B1;
  e.B.bottomRightCorner(no, 1) = Bo;
  e.Q.topLeftCorner(n1, n1) = Q1;
  e.Q.bottomRightCorner(no, no) = Qo;
  e.R(0, 0) = R1(0, 0);
  e.R(1, 1) = 1;
  const CareResult other = SolveCare(Ao, Bo, Qo, Ro);
  EXPECT_EQ(other.status, CareStatus::kSuccess) << other.message;
  e.Xo = other.X;
  return e;
}

StateMatrix Embedded::WithOtherBlock(const MatrixXd& X1) const {
  StateMatrix X = StateMatrix::Zero();
  X.topLeftCorner(n1, n1) = X1;
  X.bottomRightCorner(6 - n1, 6 - n1) = Xo;
  return X;
}

}  // namespace trms::testing
