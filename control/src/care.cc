// The dynamic-size CARE API of care.h (SolveCare, SolveCareWarm): the one
// algorithm of care_impl.h on a workspace sized at run time.
#include <string>

#include "care_impl.h"

namespace trms {
namespace care_detail {
namespace {

bool DimensionsOk(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                  const Eigen::MatrixXd& R, Outcome* o) {
  const auto n = A.rows(), m = B.cols();
  if (n < 1 || A.cols() != n) {
    *o = Fail(CareStatus::kBadDimensions, "A is %ldx%ld, must be square and non-empty",
              static_cast<long>(A.rows()), static_cast<long>(A.cols()));
  } else if (m < 1 || B.rows() != n) {
    *o = Fail(CareStatus::kBadDimensions, "B is %ldx%ld, must be %ldxm with m >= 1",
              static_cast<long>(B.rows()), static_cast<long>(B.cols()), static_cast<long>(n));
  } else if (Q.rows() != n || Q.cols() != n) {
    *o = Fail(CareStatus::kBadDimensions, "Q is %ldx%ld, must be %ldx%ld",
              static_cast<long>(Q.rows()), static_cast<long>(Q.cols()), static_cast<long>(n),
              static_cast<long>(n));
  } else if (R.rows() != m || R.cols() != m) {
    *o = Fail(CareStatus::kBadDimensions, "R is %ldx%ld, must be %ldx%ld",
              static_cast<long>(R.rows()), static_cast<long>(R.cols()), static_cast<long>(m),
              static_cast<long>(m));
  } else {
    return true;
  }
  return false;
}


CareResult MakeResult(const DynamicWorkspace& ws, const Outcome& o) {
  CareResult r;
  r.status = o.status;
  r.message = o.text;
  r.residual = ws.residual;
  if (o.ok()) {
    r.X = ws.X;
    r.K = ws.K;
    r.closed_loop_eigenvalues = ws.closed_loop;
  }
  return r;
}

void Load(DynamicWorkspace& ws, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
          const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  ws.Resize(static_cast<int>(A.rows()), static_cast<int>(B.cols()));
  ws.A = A;
  ws.B = B;
  ws.Q = Q;
  ws.R = R;
}


}  // namespace
}  // namespace care_detail


using care_detail::Outcome;

namespace {
// Checks the dimensions, loads the workspace and runs the one solve sequence
// (care_impl.h) from X0 (nullptr: the robust path only).
CareResult SolveDynamic(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                        const Eigen::MatrixXd* X0, const CareOptions& options) {
  std::string why;
  TRMS_DEMAND_MSG(options.IsValid(&why), "CareOptions: " + why);
  Outcome o;
  care_detail::DynamicWorkspace ws;
  ws.residual = std::numeric_limits<double>::quiet_NaN();
  if (!care_detail::DimensionsOk(A, B, Q, R, &o)) return care_detail::MakeResult(ws, o);
  if (X0 != nullptr && (X0->rows() != A.rows() || X0->cols() != A.rows())) {
    o = care_detail::Fail(CareStatus::kBadDimensions, "X0 is %ldx%ld, must be %ldx%ld",
                          static_cast<long>(X0->rows()), static_cast<long>(X0->cols()),
                          static_cast<long>(A.rows()), static_cast<long>(A.rows()));
    return care_detail::MakeResult(ws, o);
  }
  care_detail::Load(ws, A, B, Q, R);
  care_detail::SolveTrace trace;
  o = care_detail::SolveSequence(ws, options, X0, /*want_eigenvalues=*/true, &trace);
  CareResult r = care_detail::MakeResult(ws, o);
  r.used_warm_start = trace.used_warm_start;
  r.fell_back = trace.fell_back;
  r.newton_iterations = trace.newton_iterations;
  return r;
}
}  // namespace

CareResult SolveCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const CareOptions& options) {
  return SolveDynamic(A, B, Q, R, nullptr, options);
}

CareResult SolveCareWarm(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                         const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                         const Eigen::MatrixXd& X0, const CareOptions& options) {
  return SolveDynamic(A, B, Q, R, &X0, options);
}

}  // namespace trms
