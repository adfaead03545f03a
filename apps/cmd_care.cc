// trms care: solve a CARE from a JSON file (like MATLAB's icare), for checking
// a design by hand. Format: trms/care_io.h.
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "commands.h"
#include "trms/care.h"
#include "trms/care_io.h"
#include "trms/errors.h"
#include "trms/io.h"
#include "trms/output_policy.h"

namespace trms::app {

namespace {
struct CareArgs {
  std::string in, out;
  bool no_balance = false;
  bool no_psd_check = false;
};

int RunCare(const CareArgs& a) {
  OutputPlan plan;
  plan.Input("--in", a.in);
  plan.File("--out", a.out);
  plan.Check();
  const CareProblem p = LoadCareProblem(a.in);
  CareOptions options;
  options.balance = !a.no_balance;
  if (a.no_psd_check) options.q_psd_tolerance = std::numeric_limits<double>::infinity();
  const CareResult r = SolveCare(p.A, p.B, p.Q, p.R, options);
  // Weights outside the CARE's domain are bad input (exit 2, nothing
  // written); a problem without a stabilising solution is a verdict (exit 1).
  if (r.status == CareStatus::kRNotPositiveDefinite || r.status == CareStatus::kQNotSymmetricPsd ||
      r.status == CareStatus::kNonFiniteInput || r.status == CareStatus::kBadDimensions) {
    throw InputError(a.in + ": " + CareStatusName(r.status) + ": " + r.message);
  }
  const std::string json = CareResultToJson(r);
  if (a.out.empty()) {
    std::fputs(json.c_str(), stdout);
  } else {
    WriteFileAtomically(a.out, json);
    std::printf("trms care: n = %ld, m = %ld: %s, relative residual %s -> %s\n",
                static_cast<long>(p.A.rows()), static_cast<long>(p.B.cols()),
                CareStatusName(r.status),
                std::isfinite(r.residual) ? FormatDouble(r.residual).c_str() : "n/a (no solution)",
                a.out.c_str());
  }
  if (r.status != CareStatus::kSuccess) {
    std::fprintf(stderr, "trms care: %s: %s\n", CareStatusName(r.status), r.message.c_str());
    return kExitFailed;
  }
  return kExitOk;
}
}  // namespace

void RegisterCare(CLI::App& app, CommandRegistry& registry) {
  auto args = std::make_shared<CareArgs>();
  CLI::App* sub = app.add_subcommand(
      "care",
      "Solve the CARE A'X + XA - XBR^-1B'X + Q = 0 for the stabilising X (Schur method); "
      "exit 1 when there is none");
  sub->add_option("--in", args->in,
                  "Problem (JSON): {\"A\": [[..]], \"B\": [[..]], \"Q\": [[..]], \"R\": [[..]]}, "
                  "row-major")
      ->required();
  sub->add_option("--out", args->out,
                  "Result (JSON: X, K, residual, status, message, closed_loop_eigenvalues); "
                  "default: stdout");
  sub->add_flag("--no-balance", args->no_balance, "Do not balance the Hamiltonian pencil");
  sub->add_flag("--no-psd-check", args->no_psd_check,
                "Accept a Q that is not positive semidefinite (symmetry is still required), as "
                "SciPy's solve_continuous_are does");
  registry.Add(sub, [args]() { return RunCare(*args); });
}

}  // namespace trms::app
