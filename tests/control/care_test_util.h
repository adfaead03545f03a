// Helpers shared by the CARE tests (care_test.cc, care_warm_test.cc,
// care_status_test.cc, carex_test.cc). The tests were one unit of 70 s and
// 1.3 GB of compile (issue 11); split by topic, each unit instantiates only
// what it uses, and the helpers below compile once in care_test_util.cc.
#pragma once

#include <limits>
#include <random>

#include <Eigen/Dense>

#include "../spectra.h"
#include "trms/care.h"
#include "trms/model.h"

namespace trms::testing {

// The residual the Schur path's Newton refinement aims at (care.h, step 6):
// a well-conditioned problem ends at or below it.
inline constexpr double kTargetResidual = 16 * std::numeric_limits<double>::epsilon();

// max |XA + A'X + Q - XB R^-1 B'X|, the quantity SciPy's test_solvers.py
// compares with zero (assert_array_almost_equal(res, 0, decimal)).
double MaxAbsResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                      const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                      const Eigen::MatrixXd& X);

// Entries drawn from N(0, 1), column by column.
Eigen::MatrixXd RandomMatrix(std::mt19937_64& rng, int rows, int cols);

// r succeeded, A - B K is stable (checked here and by r's own eigenvalues)
// and X is exactly symmetric. Fatal failures: wrap in ASSERT_NO_FATAL_FAILURE.
void ExpectStabilising(const CareResult& r, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);

struct Problem {
  Eigen::MatrixXd A, B, Q, R;
};

// Random A (typically with unstable modes), B, a PSD Q of rank about n/2 and
// an SPD R: stabilisable and detectable with probability one.
Problem RandomProblem(std::mt19937_64& rng, int n, int m);

// The TRMS linearised at (x, u) with the tests' weights.
struct TrmsProblem {
  StateMatrix A, Q;
  InputMatrix B;
  Eigen::Matrix2d R;
};

TrmsProblem TrmsAt(const StateVector& x, const InputVector& u);

// A small problem (n1 <= 5 states, one input) as the first block of a
// block-diagonal 6-state, 2-input one, for the shipped FixedCareSolver<6, 2>
// (the fixed-size solver the control loop runs; no other size is compiled).
// The other block, diag(-1, ..., -(6 - n1)) driven by the second input
// through ones, with Q = I and R = 1, is stable, controllable and decoupled:
// X = blkdiag(X1, Xo), K = blkdiag(K1, Ko), and the problem's status is the
// small one's (a NaN, an indefinite R or Q block, an unreachable unstable
// mode, Hamiltonian eigenvalues on the axis).
struct Embedded {
  StateMatrix A, Q;
  InputMatrix B;
  Eigen::Matrix2d R;
  Eigen::MatrixXd Xo;  // the other block's stabilising solution (SolveCare)
  int n1 = 0;
  // blkdiag(X1, Xo): a warm start whose other block is already solved.
  StateMatrix WithOtherBlock(const Eigen::MatrixXd& X1) const;
};

Embedded Embed(const Eigen::MatrixXd& A1, const Eigen::MatrixXd& B1, const Eigen::MatrixXd& Q1,
               const Eigen::MatrixXd& R1);

}  // namespace trms::testing
