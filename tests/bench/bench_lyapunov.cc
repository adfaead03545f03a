// The Newton-Kleinman step's Lyapunov solve Ac' X + X Ac = -W of the
// controller's FixedCareSolver<6, 2> (control/src/care_impl.h), both ways in
// the same run (issue 11):
//   BM_LyapunovSolve6Elimination    the 21 x 21 elimination of the operator on
//                                   symmetric matrices (the step's solve before)
//   BM_LyapunovSolve6SecondOrder    its 18 x 18 form for Ac = [0 I 0; G H] (the
//                                   step's solve now)
//   BM_LyapunovSolve6BartelsStewart Eigen's real Schur form of Ac and the
//                                   quasi-triangular solve
//   BM_LyapunovSolve6SchurDtrsyl    the same Schur form, LAPACK's DTRSYL for the
//                                   quasi-triangular solve
//   BM_LyapunovSolve6DgeesDtrsyl    LAPACK's DGEES and DTRSYL (the dynamic-size
//                                   solver's method) on the fixed-size workspace
// on the Ac = A - B K, W = Q + K'RK of the fig4 closed loop's last sample
// (default controller, nominal plant, K from that sample's X: the Newton
// step after the loop's last). Counter rel_diff: ||X - X_elim|| / ||X_elim||,
// X_elim the elimination's solution; residual: ||Ac'X + X Ac + W||_F /
// (2 ||Ac||_F ||X||_F + ||W||_F).
//   build/bin/trms_bench --benchmark_filter=BM_Lyapunov --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true
#include <cstdlib>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>

#include "care_impl.h"
#include "trms/closed_loop.h"
#include "trms/controller.h"
#include "trms/controller_config.h"
#include "trms/rh_lqr.h"
#include "trms/scenario.h"

namespace {

using Workspace = trms::care_detail::Workspace<6, 2>;

struct LoopLyapunov {
  Workspace::MatN Ac, W, X_elim;
};

const LoopLyapunov& Fig4LastSample() {
  static const LoopLyapunov problem = [] {
    const std::string dir = TRMS_SOURCE_DIR;
    const trms::ControllerConfig cfg =
        trms::LoadControllerConfig(dir + "/data/controllers/default.yaml");
    const trms::Scenario fig4 = trms::LoadScenario(dir + "/data/scenarios/fig4.yaml");
    auto ctrl = trms::MakeController(cfg, trms::NominalParameters());
    const trms::ClosedLoopResult r = trms::RunClosedLoop(fig4, trms::NominalParameters(), *ctrl);
    const auto* lqr = dynamic_cast<const trms::RhLqr*>(ctrl.get());
    if (!r.ok() || lqr == nullptr) std::abort();
    const trms::RhLqr::Internals& in = lqr->internals();
    const Eigen::Matrix2d R = ctrl->last_step().R_diag.asDiagonal();
    LoopLyapunov p;
    p.Ac = in.A - in.B * in.K;
    p.W = cfg.Q + in.K.transpose() * R * in.K;
    auto ws = std::make_unique<Workspace>();
    ws->Ac = p.Ac;
    ws->W = p.W;
    if (!trms::care_detail::SolveLyapunovElimination(*ws)) std::abort();
    p.X_elim = ws->X;
    return p;
  }();
  return problem;
}

template <bool (*Solve)(Workspace&)>
void LyapunovBenchmark(benchmark::State& state) {
  const LoopLyapunov& p = Fig4LastSample();
  auto ws = std::make_unique<Workspace>();
  ws->Ac = p.Ac;
  ws->W = p.W;
  for (auto _ : state) {
    if (!Solve(*ws)) state.SkipWithError("the Lyapunov solve failed");
    benchmark::DoNotOptimize(ws->X.data());
    benchmark::ClobberMemory();
  }
  state.counters["rel_diff"] = (ws->X - p.X_elim).norm() / p.X_elim.norm();
  state.counters["residual"] = (p.Ac.transpose() * ws->X + ws->X * p.Ac + p.W).norm() /
                               (2 * p.Ac.norm() * ws->X.norm() + p.W.norm());
}

void BM_LyapunovSolve6Elimination(benchmark::State& state) {
  LyapunovBenchmark<&trms::care_detail::SolveLyapunovElimination<Workspace>>(state);
}
BENCHMARK(BM_LyapunovSolve6Elimination);

// The 18-unknown form for Ac's second-order structure (the step's solve now);
// counter second_order: 1 when the loop's Ac has that structure.
void BM_LyapunovSolve6SecondOrder(benchmark::State& state) {
  LyapunovBenchmark<&trms::care_detail::SolveLyapunovSecondOrder<Workspace>>(state);
  auto ws = std::make_unique<Workspace>();
  ws->Ac = Fig4LastSample().Ac;
  state.counters["second_order"] = trms::HasPositionRows(ws->Ac) ? 1 : 0;
}
BENCHMARK(BM_LyapunovSolve6SecondOrder);

void BM_LyapunovSolve6BartelsStewart(benchmark::State& state) {
  LyapunovBenchmark<&trms::care_detail::SolveLyapunovBartelsStewart<Workspace>>(state);
}
BENCHMARK(BM_LyapunovSolve6BartelsStewart);

// Bartels-Stewart with LAPACK's quasi-triangular Sylvester solver.
bool SchurDtrsyl(Workspace& ws) {
  ws.schur.compute(ws.Ac, /*computeU=*/true);
  if (ws.schur.info() != Eigen::Success) return false;
  const auto& U = ws.schur.matrixU();
  ws.T = ws.schur.matrixT();
  ws.T2.noalias() = ws.W * U;
  ws.T1.noalias() = -U.transpose() * ws.T2;
  const int n = 6, isgn = 1;
  int info = 0;
  double scale = 1;
  dtrsyl_("T", "N", &isgn, &n, &n, ws.T.data(), &n, ws.T.data(), &n, ws.T1.data(), &n, &scale,
          &info, 1, 1);
  if (info != 0 || !(scale > 0)) return false;
  ws.T2.noalias() = U * ws.T1;
  ws.X.noalias() = ws.T2 * U.transpose();
  ws.X /= scale;
  ws.T1 = ws.X.transpose();
  ws.X = 0.5 * (ws.X + ws.T1);
  return true;
}

void BM_LyapunovSolve6SchurDtrsyl(benchmark::State& state) {
  LyapunovBenchmark<&SchurDtrsyl>(state);
}
BENCHMARK(BM_LyapunovSolve6SchurDtrsyl);

// Bartels-Stewart by LAPACK alone (DGEES + DTRSYL).
bool DgeesDtrsyl(Workspace& ws) {
  const int n = 6, isgn = 1, lwork = Workspace::kWork;
  int sdim = 0, info = 0;
  ws.T = ws.Ac;
  dgees_("V", "N", nullptr, &n, ws.T.data(), &n, &sdim, ws.wr.data(), ws.wi.data(), ws.U.data(),
         &n, ws.work.data(), &lwork, ws.bwork.data(), &info, 1, 1);
  if (info != 0) return false;
  ws.T2.noalias() = ws.W * ws.U;
  ws.T1.noalias() = -ws.U.transpose() * ws.T2;
  double scale = 1;
  dtrsyl_("T", "N", &isgn, &n, &n, ws.T.data(), &n, ws.T.data(), &n, ws.T1.data(), &n, &scale,
          &info, 1, 1);
  if (info != 0 || !(scale > 0)) return false;
  ws.T2.noalias() = ws.U * ws.T1;
  ws.X.noalias() = ws.T2 * ws.U.transpose();
  ws.X /= scale;
  ws.T1 = ws.X.transpose();
  ws.X = 0.5 * (ws.X + ws.T1);
  return true;
}

void BM_LyapunovSolve6DgeesDtrsyl(benchmark::State& state) {
  LyapunovBenchmark<&DgeesDtrsyl>(state);
}
BENCHMARK(BM_LyapunovSolve6DgeesDtrsyl);

}  // namespace
