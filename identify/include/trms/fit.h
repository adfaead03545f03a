// Grey-box identification of the TRMS parameters from logs (issue 3): one
// parameter set shared by every log, one initial state per log, fitted by
// multiple shooting with Ceres.
//
// Formulation (see shooting.h for the residuals):
//  * Scaling. Every parameter enters the problem through a dimensionless
//    theta_i of order one:
//      p_i = p_i,start exp(theta_i)  for a parameter with a domain in [0, inf)
//                                    and a positive start (all but 4 of them);
//      p_i = scale_i theta_i         for the signed a2, a3, b1, ah0 (and a
//                                    parameter starting at 0), scale_i =
//                                    |p_i,start| (|nominal_i| if that is 0).
//    The log scaling keeps positive parameters positive without a bound and
//    turns the multiplicative near-symmetries of the model (e.g. with the
//    rotor speeds unmeasured, omega -> lambda omega with a7 / lambda,
//    kfv / lambda^2, ktv / lambda^2, ...) into straight lines in theta, along
//    which Levenberg-Marquardt moves in a few steps instead of crawling
//    along a curved valley. The linear scaling has no singularity at 0, so
//    the signed parameters may cross it. (The analysis below uses linear
//    relative coordinates for all of them.)
//  * One parameter block theta: the free parameters in 24 slots when at most
//    24 are free (the default set; the fixed ones are constants of the
//    residual, unused slots are held by a ceres::SubsetManifold), else all
//    29 with the fixed ones held by the manifold. The compact block keeps the
//    Jet at 6 + 24 = 30 directions (shooting.h).
//  * Bounds: the physical domain of ParameterTable() narrowed by the user
//    (--bound). A bound 0 of a log-scaled parameter holds by construction (a
//    floor of 1e-12 x start keeps exp from underflowing); an open bound "> 0"
//    of a linear one becomes ">= 1e-6 scale_i". A step that leaves the
//    physical domain (ValidateParameters: e.g. M not positive definite at some
//    pitch) is rejected, so the result is always a valid parameter set.
//  * Robust loss: per sample (shooting.h). A robust fit is solved twice: by
//    least squares from the start, then with the loss from there (a robust
//    cost is flat at the large residuals of a poor start).
//  * Stopping: Ceres' tolerances and a statistical rule (FitOptions::
//    stagnation_cost_change). The iteration limit is a failed fit; so is a
//    converged fit whose residuals are > 10 x the noise (s^2 > 100).
//  * Segments of `segment_seconds` (the last one takes the remainder); each
//    segment's initial state is a 6-block. The continuity residuals are
//    weighted by 1 / (continuity_sigma_ratio sigma_i): with the default 0.01
//    the defects at the optimum are ~1 % of the noise, so the solution is the
//    output-error (simulation-error) estimate, while the shooting keeps the
//    iterations away from the local minima of single shooting.
//  * Noise levels sigma_c: given per channel, or estimated per log and
//    channel from the second differences: for white noise e of std sigma,
//    e_{k+1} - 2 e_k + e_{k-1} has std sqrt(6) sigma, while a smooth signal
//    sampled at 100 Hz contributes only dt^2 y''. The estimate is the MAD
//    (1.4826 median |d - median d|) of the second differences over sqrt(6),
//    robust to the few samples where y'' jumps (input steps).
//  * Linear algebra: Levenberg-Marquardt with a sparse Cholesky of the normal
//    equations (SPARSE_NORMAL_CHOLESKY by default; SPARSE_SCHUR, DENSE_SCHUR,
//    ITERATIVE_SCHUR on request). A segment's residual block touches s_j,
//    theta and s_{j+1}, so the elimination ordering puts the even segments'
//    states first (an independent set: the Schur solvers' e-blocks); the odd
//    segments' states and theta follow, block tridiagonal plus the dense theta
//    border.
//
// Uncertainty (at the optimum):
//  * s^2 = 2 cost / dof, dof = m_meas - n_free - 6 n_logs (the continuity
//    residuals pin all but one state per log).
//  * Identifiability and covariance are computed in the linear relative
//    coordinates u_i = p_i / a_i of every parameter, whatever coordinates
//    the fit moved in. For a log-scaled (positive) parameter a_i = |the
//    estimate|, so that a unit of u is 100 % of the estimate and the verdicts
//    do not depend on the start (from a start 100 x off, units of the start
//    made relative errors 100 x off either way); a signed one keeps its start
//    (or |nominal|) as the unit, since it may end at or across 0. So does a
//    positive one the fit drove below kCollapsedFraction x its start (toward
//    0: the logs do not hold it up): in the log coordinates a parameter that
//    tends to 0 loses its sensitivity dr/dtheta = p dr/dp, and in units of a
//    tiny estimate its direction turns numerically null and hides the
//    uncertainty it induces in the others; dr/du = start dr/dp keeps it.
//  * Identifiability: F = the reduced (states eliminated by their Schur
//    complement) Gauss-Newton matrix of u, J_u^T (I - P_x) J_u. Its
//    eigen-decomposition gives the singular values sigma_k of the scaled
//    Jacobian with the states profiled out, and the directions v_k. A
//    direction is near-null when sigma_k <= rank_tolerance sigma_max or when
//    its relative standard deviation s / sigma_k exceeds
//    identifiability_threshold; the parameters dominating it are those with
//    |v_ik| >= 0.5 max_i |v_ik|, and the suggestion to fix is the one with the
//    largest |v_ik| (not already suggested). A parameter is unidentifiable when
//    it dominates a near-null direction or its relative standard error
//    s sqrt(F^+_ii) (std error / scale_i) exceeds identifiability_threshold.
//    Unidentifiable parameters get no standard error (NaN), never a
//    confident-looking one.
//  * Covariance of u by ceres::Covariance, times s^2, mapped to physical
//    units by the scales (cov p = S cov u S). It is computed on
//    an equivalent compressed problem: each segment's Jacobian J_b (hundreds
//    of rows) is replaced by the R factor of its QR decomposition (at most
//    6 + n + 6 rows), which leaves J^T J, hence the covariance, unchanged and
//    makes ceres::Covariance ~30x faster. SPARSE_QR gives the marginal
//    covariance (all states accounted for); if the Jacobian is rank
//    deficient, DENSE_SVD (pseudo-inverse) when the compressed Jacobian is
//    small enough for a dense SVD, else SPARSE_QR with the unidentifiable
//    parameters held (conditional on them; the report says so). Standard
//    errors of unidentifiable parameters are never reported.
//    95 % interval: estimate +- 1.96 std error (normal quantile; dof is large
//    for any log worth fitting), clipped to the bounds in the reports.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "trms/log.h"
#include "trms/parameters.h"
#include "trms/shooting.h"

namespace trms {

// Which parameters are free, and their bounds [lower, upper] in physical units.
struct ParameterSpec {
  std::array<bool, kNumParameters> free{};
  std::array<double, kNumParameters> lower{};
  std::array<double, kNumParameters> upper{};
  std::array<bool, kNumParameters> lower_open{};  // "> lower" (from the domain)

  // ParameterTable(): free_by_default among the parameters `structure` uses
  // (the structural ones of another model are fixed), bounds = the physical
  // domain. A voltage-input model also holds b2 fixed: its torques have no
  // absolute scale otherwise (IsTorqueScale; docs/model.md "Actuator"), and
  // the gravity moment is the one a static test measures.
  static ParameterSpec Default(const ModelStructure& structure = ModelStructure());
  std::vector<int> FreeIndices() const;
  int NumFree() const;
};

// "--free a1,b2,Cc": exactly these are free, every other one fixed.
// "--fix kg,Fv": the defaults minus these. Throw InputError naming an unknown
// name or eps_f (a model setting, never fitted).
void SetFreeList(const std::string& flag, const std::string& list, ParameterSpec* spec);
void SetFixList(const std::string& flag, const std::string& list, ParameterSpec* spec);
// The parameter indices of a comma-separated list of names (InputError naming
// `flag` for an unknown one).
std::vector<int> ParameterList(const std::string& flag, const std::string& list);
// "name=lo:hi" (either side may be empty: keep that bound). Bounds may narrow
// the physical domain, not widen it (a value outside it is not a TRMS).
void ApplyBound(const std::string& text, ParameterSpec* spec);
// Throws InputError (naming `source`, the parameter, its value and bounds)
// when a starting value is outside its bounds.
void CheckStartInBounds(const Parameters& start, const ParameterSpec& spec,
                        const std::string& source);

enum class LinearSolver { kSparseSchur, kDenseSchur, kIterativeSchur, kSparseNormalCholesky };
const char* LinearSolverName(LinearSolver s);  // "sparse_schur", ...
LinearSolver ParseLinearSolver(const std::string& name);  // throws InputError

// One Levenberg-Marquardt iteration (for progress lines).
struct FitIteration {
  int iteration = 0;
  double cost = 0;
  double cost_change = 0;
  double gradient_max_norm = 0;
  double step_norm = 0;
  double trust_region_radius = 0;
  int linear_solver_iterations = 0;
  double seconds = 0;  // cumulative
  bool successful = false;
};

struct FitOptions {
  double segment_seconds = 1.0;  // shooting segment length [s]
  int substeps = 1;              // RK4 steps per sample interval
  int num_threads = 1;           // Ceres evaluation, linear solver, covariance
  int max_iterations = 100;      // LM iterations per stage (a robust loss or a continuation adds
                                 // stages); reaching it in the last is a failed fit
  double function_tolerance = 1e-8;
  double parameter_tolerance = 1e-8;
  double gradient_tolerance = 1e-10;
  // Statistical stopping rule (FitCallback in fit.cc): stop when, at the noise
  // level (cost >= 0.1 m/2), `stagnation_iterations` successive iterations
  // each lower the cost (= chi^2 / 2) by less than stagnation_cost_change,
  // and so would the rest, extrapolated from the last two decreases (not a
  // crawl). 0 disables it (noise-free data, where the cost is far below m/2
  // anyway).
  double stagnation_cost_change = 0.05;
  int stagnation_iterations = 3;
  LossType loss = LossType::kNone;
  double loss_scale = 2.0;       // robust loss scale, in units of sigma
  // kSparseNormalCholesky repeats to the bit for a given thread count;
  // kSparseSchur's threaded elimination sums in the order its threads finish,
  // bit-reproducible on 1 thread only (README "Known limits"; measured 7 %
  // faster on BM_Identify2x60s).
  LinearSolver linear_solver = LinearSolver::kSparseNormalCholesky;
  // Noise level per state channel [rad, rad/s]; > 0: given (every log);
  // 0: estimated from each log's data.
  std::array<double, kNx> noise_sigma{};
  // Quantisation step per channel [unit] (an encoder's count, e.g. 2 pi / 2048
  // = 3.07 mrad); 0: none. Uniform quantisation error has std q / sqrt(12):
  // the channel's noise level is sqrt(noise_sigma^2 + q^2 / 12) when
  // noise_sigma is given, else max(estimated, q / sqrt(12)) (the estimate
  // from the data already contains the quantisation error; q / sqrt(12) is
  // its floor for a channel that barely moves between counts).
  std::array<double, kNx> quantization{};
  // Channels used in the residuals (those also present in a log). When
  // channels_explicit, each must be present in at least one log.
  std::array<bool, kNx> use_channel{{true, true, true, true, true, true}};
  bool channels_explicit = false;
  // Per-log encoder offsets (offsets.h): one unknown per training log and
  // listed channel (alpha_v, alpha_h only) that measures it.
  std::array<bool, kNx> fit_offsets{};
  // Rotor speeds in arbitrary units (speed_scale.h): one scale per listed
  // channel (omega_m, omega_t only), shared by every log: the model's rotor
  // speed [rad/s] = scale x the logged value; its start speed_scale_start[c]
  // (0: 1). A given noise_sigma / quantization of such a channel is in the
  // logged unit.
  std::array<bool, kNx> fit_speed_scale{};
  std::array<double, kNx> speed_scale_start{};
  // Free parameters held at their start in a first stage (a least-squares
  // fit of the others), then freed from there with the segment states the
  // first stage found: the coupling terms of a poor start otherwise pull the
  // main terms into a local minimum (docs/identify.md, the section on
  // angles-only closed-loop logs). Empty: no such stage.
  std::vector<int> first_stage_hold;
  double continuity_sigma_ratio = 0.01;    // sigma^cont = ratio * sigma
  // > 0: the stages before the last weight the continuity defects with this
  // ratio instead (1: as loosely as the measurements), the last stage with
  // continuity_sigma_ratio: a continuation that widens the basin of a fit
  // whose logs miss states (angles-only logs: with stiff continuity the
  // iterations creep; docs/identify.md). 0: off.
  // (LooseContinuityRatioValid: 0, or in [continuity_sigma_ratio, 1].)
  double loose_continuity_ratio = 0;
  double identifiability_threshold = 0.5;  // relative std error above: not determined
  double rank_tolerance = 1e-8;            // sigma_k / sigma_max below: exact null direction
  std::function<void(const FitIteration&)> progress;  // may be empty
  bool IsValid(std::string* why) const;
};

// The range FitOptions::IsValid accepts for loose_continuity_ratio: 0 (off),
// or a ratio in [continuity_sigma_ratio, 1]. Apart, so that a caller parsing
// a user's value (the CLI) names its own flag in the error.
bool LooseContinuityRatioValid(double loose_ratio, double continuity_sigma_ratio);

enum class FitStatus {
  kConverged,       // Ceres converged (function, gradient or parameter tolerance)
  kIterationLimit,  // max_iterations reached: not a usable fit
  kFailed,          // the solver failed (the model is not defined along the logs, ...), or
                    // it converged to residuals > 10 x the noise (s^2 > 100: a local
                    // minimum that does not follow the logs, or --noise far too small)
};
const char* FitStatusName(FitStatus s);  // "converged", "iteration_limit", "failed"

// A near-null direction of the scaled reduced Jacobian.
struct NullDirection {
  double singular_value = 0;
  double relative_std = 0;  // s / singular_value (inf for an exact null direction)
  std::vector<std::pair<int, double>> dominant;  // (parameter index, v_ik), |v| descending
  int suggest_fix = -1;     // parameter index
};

// Per-log part of the fit.
struct LogEstimate {
  std::string name;
  std::array<bool, kNx> channels{};           // channels in the residuals
  std::array<double, kNx> sigma{};            // noise level used [unit] (0: not used)
  std::array<bool, kNx> sigma_estimated{};
  std::vector<size_t> segment_starts;         // first sample of each segment
  std::vector<StateVector> segment_states;    // fitted s_j
  StateVector x0 = StateVector::Zero();       // = segment_states[0]
  double max_continuity_defect = 0;           // max |x_end - s_next| / sigma_i (noise units)
  std::array<double, kNx> residual_rms{};     // RMS measurement residual [unit]
  // y - y_hat at every sample of the log on the fitted segments (no robust
  // loss applied) [unit]; 0 in the channels not in the residuals. Filled for
  // a fit that got to the analysis (the residual tests, residual_analysis.h).
  std::vector<StateVector> residuals;
  // Encoder offsets (FitOptions::fit_offsets; offsets.h) [rad]: fitted where
  // offset_fitted; std error NaN where not determined (offset_determined false).
  std::array<bool, kNx> offset_fitted{};
  std::array<double, kNx> offset{};
  std::array<double, kNx> offset_std_error{};
  std::array<bool, kNx> offset_determined{};
};

struct CovarianceInfo {
  bool ok = false;
  std::string algorithm;             // "SPARSE_QR", "DENSE_SVD"
  std::vector<int> conditional_on;   // parameters held while computing it
  std::string message;
};

// The repeat of a fit from its estimate (identify.cc RefitAtEstimate).
enum class Recentring {
  kNone,          // not due: the fit ended near its start, or the user gave the start
  kRepeated,      // repeated; the analysis is in units of the estimate
  kRepeatFailed,  // the repeat did not converge; the first fit is kept
};
const char* RecentringName(Recentring r);  // "none", "repeated", "repeat_failed"

struct SolverInfo {
  int iterations = 0;
  std::string termination;  // Ceres' termination type
  std::string message;      // Ceres' message
  double seconds = 0;             // Ceres' Solve [s, wall]
  double analysis_seconds = 0;    // Jacobian at the optimum, singular values [s]
  double covariance_seconds = 0;  // ceres::Covariance [s]
  double initial_cost = 0;
  double final_cost = 0;
  // Whether the fit was repeated from its estimate (identify.h: under
  // --init auto a fit that ended far from its start is repeated there).
  Recentring recentring = Recentring::kNone;
  // Of `iterations`, those of the repeat (0 if none, and when the repeat
  // started at the optimum and stopped at once).
  int recentring_iterations = 0;
  int num_residuals = 0;
  int num_parameter_blocks = 0;
  int num_parameters = 0;   // free scalars (tangent space)
  std::string linear_solver;
};

// A log-scaled parameter whose estimate ended below this fraction of its
// start has its start, not its estimate, as the analysis's unit (fit.h
// "Uncertainty").
inline constexpr double kCollapsedFraction = 1e-3;

struct FitResult {
  FitStatus status = FitStatus::kFailed;
  std::string message;
  Parameters start;      // starting values
  Parameters estimate;   // fitted (fixed ones = start)
  ParameterSpec spec;
  std::array<double, kNumParameters> scale{};
  std::array<bool, kNumParameters> log_scale{};  // p = scale exp(theta) where true
  // The analysis's unit of each parameter ("Uncertainty" above): |estimate|
  // for a log-scaled one (scale if it collapsed below kCollapsedFraction x
  // scale), scale else.
  std::array<double, kNumParameters> analysis_scale{};
  std::vector<int> free;              // free parameter indices (the order below)
  std::vector<double> std_error;      // [unit]; NaN when undefined
  // s sqrt(F^+_ii) = std error / analysis_scale; inf if null.
  std::vector<double> relative_std_error;
  Eigen::MatrixXd covariance;         // free x free [units]; NaN rows for undefined
  Eigen::MatrixXd correlation;
  Eigen::VectorXd singular_values;    // descending
  Eigen::MatrixXd singular_vectors;   // columns v_k (free x free), same order
  std::vector<NullDirection> null_directions;
  std::vector<int> unidentifiable;    // parameter indices
  std::vector<int> at_bound;          // parameter indices that ended on a bound
  double residual_variance = 0;       // s^2
  long dof = 0;
  CovarianceInfo covariance_info;
  SolverInfo solver;
  std::vector<LogEstimate> logs;
  // Rotor-speed scales (FitOptions::fit_speed_scale; speed_scale.h) [rad/s
  // per logged unit]: fitted where speed_scale_fitted; std error NaN where
  // not determined. The sigma, residual_rms and residuals of a scaled channel
  // are in rad/s at the start scale (sigma) resp. at the fitted scale.
  std::array<bool, kNx> speed_scale_fitted{};
  std::array<double, kNx> speed_scale_start{};
  std::array<double, kNx> speed_scale{};
  std::array<double, kNx> speed_scale_std_error{};
  std::array<bool, kNx> speed_scale_determined{};
  std::vector<std::string> warnings;
  bool ok() const { return status == FitStatus::kConverged; }
  bool IsIdentifiable(int parameter) const;
};

struct FitLog {
  std::string name;          // report key
  const Log* log = nullptr;  // must outlive the call
};

// The fit. Throws InputError for bad input: no log, a log shorter than one
// segment, no input excitation in any log, alpha_v or alpha_h measured in no
// log, a requested channel or a given noise level for a channel no log has,
// no free parameter, a start outside the bounds, fewer residuals than
// unknowns, a log whose input kind (torque / voltage) is not the start's, a
// free parameter the start's model does not use (kum on a torque-input model,
// kfh_neg on a symmetric one). Numerical outcomes (iteration limit, solver failure) are the
// status; a poorly exciting log is a warning naming the parameters.
FitResult FitParameters(const std::vector<FitLog>& logs, const Parameters& start,
                        const ParameterSpec& spec, const FitOptions& options);

// The same fit started from the segment states and encoder offsets of an
// earlier fit on the same logs (`warm`: its FitResult::logs) instead of the
// guess from the logs (GuessStates, offsets 0). A log of `warm` is used when
// its name and segment starts match this fit's; the others are guessed. The
// states are physical (rad/s for a rotor speed at any speed scale), so they
// stay valid across a change of speed_scale_start, and across a change of
// every torque-scale constant by one factor (the motion is the same).
// trms::Identify hands the fit proper the anchor fit's states this way, and
// the repeat from a far estimate its first fit's: re-guessed from the logs,
// the fit proper after the anchor restarted at ~1e5 x the anchor's cost.
FitResult FitParameters(const std::vector<FitLog>& logs, const Parameters& start,
                        const ParameterSpec& spec, const FitOptions& options,
                        const std::vector<LogEstimate>& warm);

// sigma estimate of white noise on a smooth signal (see the header comment);
// 0 for fewer than 3 samples.
double EstimateNoiseSigma(const std::vector<double>& y);

// The noise level of a channel from the given level (0: none given), the
// estimate from the data and the quantisation step q (0: none), as
// FitOptions::quantization describes.
double CombinedNoiseLevel(double given, double estimated, double q);

// A starting guess of the state at every sample of `log`: measured channels
// smoothed (local quadratic fit over +-50 ms), unmeasured rates from the local
// fit's slope of the measured angle, unmeasured rotor speeds from the rotor
// equations alone (a7 dw/dt = tau - ktv w|w| - Bmr w, and the tail's)
// integrated on the log's inputs from their steady state, unmeasured angles
// from the integrated rate (or 0 / ah0).
std::vector<StateVector> GuessStates(const Log& log, const Parameters& p);

// The initial state of a log for a free-run comparison with fixed parameters:
// a least-squares fit of x0 alone on the first `window_seconds` of the log (one
// shooting segment, the channels and noise levels of `options`). With
// `options.fit_offsets` on a channel the log measures, that channel's encoder
// offset (y_logged = x + offset) is fitted as well: a held-out log has its
// own arbitrary encoder zero. The offsets are constants of the whole log, and
// a first window alone does not pin them when the log lacks the rates and
// rotor speeds (a yaw offset then trades against the tail rotor's start: an
// angles-only held-out log's alpha_h offset came out 0.11 rad off from 2 s);
// so the whole log is cut into windows of `window_seconds`, each with its
// own initial state (no continuity: a free run of each window only, which an
// unstable plant allows), and the offsets are fitted on all of them at once
// (FitSegmentStatesAndOffsets); x0 is the first window's state.
struct InitialStateEstimate {
  StateVector x0 = StateVector::Zero();
  bool ok = false;
  std::string message;
  std::array<bool, kNx> offset_fitted{};
  std::array<double, kNx> offset{};            // [rad]
  std::array<double, kNx> offset_std_error{};  // [rad]; NaN: not determined on the windows
  int num_windows = 1;                         // windows of the fit
};
InitialStateEstimate EstimateInitialState(const Log& log, const Parameters& p,
                                          double window_seconds, const FitOptions& options);

}  // namespace trms
