// The rotor-speed scale from the rotor equation's coupling term
// (speed_scale.h EstimateScaleFromCoupling).
//
// Row 3 of M qddot = I - N (docs/model.md) is, exactly,
//     a7 (domega_m + d/dt(cos(alpha_v) dalpha_h)) = tau_m - ktv omega_m|omega_m| - Bmr omega_m
// and row 4  a6 (domega_t + ddalpha_v) = tau_t - kth omega_t|omega_t| - Btr omega_t.
// With omega = S w (w the logged value) and integrated over a window
// [t_a, t_b] (no differentiation of noisy data: the input is held over a
// sample interval, the rotor terms by the trapezoidal rule):
//     dw = -(1/S) d(coupling) + c_u int u dt - c_q int w|w| dt - c_l int w dt
// with coupling = cos(alpha_v) dalpha_h (main) or dalpha_v (tail). Linear in
// the four coefficients whatever the constants are, so 1/S comes out of a
// linear least-squares fit of the logs alone. This is the only place the
// logs pin the scale: every other term of the model takes it into its
// constants (a7 S, kfv S^2, ktv S^2, ktm S^2, Bmr S; docs/identify.md), and
// the equation-error regression's criterion, dominated by the beam rows and
// by the rotor acceleration the input drives, hardly sees it.
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "trms/speed_scale.h"

namespace trms {

namespace {

// The coupling signal of sample k, or false when the log lacks it. A rate
// not in the log is the central difference of its angle.
bool Coupling(const Log& log, int channel, size_t k, double* out) {
  const int rate = channel == kOmegaM ? kDAlphaH : kDAlphaV;
  const int angle = channel == kOmegaM ? kAlphaH : kAlphaV;
  double r = 0;
  if (log.measured[rate]) {
    r = log.x[k](rate);
  } else if (log.measured[angle]) {
    const size_t a = k > 0 ? k - 1 : k, b = k + 1 < log.size() ? k + 1 : k;
    r = (log.x[b](angle) - log.x[a](angle)) / (log.t[b] - log.t[a]);
  } else {
    return false;
  }
  if (channel == kOmegaM) {
    if (!log.measured[kAlphaV]) return false;
    r *= std::cos(log.x[k](kAlphaV));
  }
  *out = r;
  return true;
}

}  // namespace

CouplingScale EstimateScaleFromCoupling(const std::vector<FitLog>& logs, int channel,
                                        double window_seconds) {
  CouplingScale out;
  const int u_index = channel == kOmegaM ? 0 : 1;
  // Rows: [d coupling, int u, int w|w| (w >= 0), int w|w| (w < 0), int w] -> dw.
  std::vector<Eigen::Matrix<double, 5, 1>> rows;
  std::vector<double> rhs;
  for (const FitLog& fl : logs) {
    const Log& log = *fl.log;
    if (!log.measured[channel] || log.size() < 3) continue;
    double c0 = 0;
    if (!Coupling(log, channel, 0, &c0)) continue;
    Eigen::Matrix<double, 5, 1> acc = Eigen::Matrix<double, 5, 1>::Zero();
    size_t a = 0;
    for (size_t k = 0; k + 1 < log.size(); ++k) {
      const double dt = log.t[k + 1] - log.t[k];
      const double w0 = log.x[k](channel), w1 = log.x[k + 1](channel);
      acc(1) += log.u[k](u_index) * dt;
      const double q0 = w0 * std::abs(w0), q1 = w1 * std::abs(w1);
      acc(q0 >= 0 ? 2 : 3) += 0.5 * q0 * dt;
      acc(q1 >= 0 ? 2 : 3) += 0.5 * q1 * dt;
      acc(4) += 0.5 * (w0 + w1) * dt;
      if (log.t[k + 1] - log.t[a] + 1e-12 < window_seconds) continue;
      double c1 = 0;
      Coupling(log, channel, k + 1, &c1);
      acc(0) = c1 - c0;
      rows.push_back(acc);
      rhs.push_back(log.x[k + 1](channel) - log.x[a](channel));
      acc.setZero();
      a = k + 1;
      c0 = c1;
    }
  }
  out.equations = static_cast<int>(rows.size());
  if (rows.size() < 10) {
    out.why = "fewer than 10 windows with the rotor speed, its input and the coupling rate";
    return out;
  }
  Eigen::MatrixXd A(rows.size(), 5);
  Eigen::VectorXd y(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    A.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
    y(static_cast<Eigen::Index>(i)) = rhs[i];
  }
  // Equilibrate the columns (they differ by orders of magnitude); drop an
  // all-zero one (no backwards speeds).
  std::vector<int> cols;
  Eigen::VectorXd norm(5);
  for (int j = 0; j < 5; ++j) {
    norm(j) = A.col(j).norm();
    if (norm(j) > 0) cols.push_back(j);
  }
  if (cols.empty() || cols[0] != 0) {
    out.why = "the coupling rate does not change in these logs";
    return out;
  }
  const int n = static_cast<int>(cols.size());
  Eigen::MatrixXd As(A.rows(), n);
  for (int j = 0; j < n; ++j) As.col(j) = A.col(cols[j]) / norm(cols[j]);
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(As);
  if (qr.rank() < n || A.rows() <= n) {
    out.why = "the rotor regression is rank deficient on these logs";
    return out;
  }
  const Eigen::VectorXd xs = qr.solve(y);
  const Eigen::VectorXd r = y - As * xs;
  const double s2 = r.squaredNorm() / static_cast<double>(A.rows() - n);
  const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(n, n).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd Rinv = R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(n, n));
  // Covariance of the permuted solution: s2 (R^T R)^-1; the coefficient of
  // column 0 is at the position the permutation moved it to.
  const Eigen::MatrixXd cov_perm = s2 * Rinv * Rinv.transpose();
  int pos = 0;
  for (int j = 0; j < n; ++j) {
    if (qr.colsPermutation().indices()(j) == 0) pos = j;
  }
  const double coef = xs(0) / norm(0);
  const double sd = std::sqrt(std::max(0.0, cov_perm(pos, pos))) / norm(0);
  out.residual_rms = std::sqrt(r.squaredNorm() / static_cast<double>(A.rows()));
  if (!(coef < 0) || !std::isfinite(coef)) {
    out.why = "the coupling coefficient has the wrong sign (the logs do not pin the scale)";
    return out;
  }
  out.scale = -1.0 / coef;
  out.relative_std = sd / std::abs(coef);
  out.ok = std::isfinite(out.scale) && std::isfinite(out.relative_std);
  if (!out.ok) out.why = "the coupling regression is not finite";
  return out;
}

}  // namespace trms
