#include "trms/fit_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "trms/errors.h"
#include "trms/io.h"
#include "trms/plot.h"

namespace trms {

namespace {

using nlohmann::json;

constexpr double kZ95 = 1.959963984540054;  // normal 97.5 % quantile

// A finite number, or null (JSON has no NaN).
json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// offsets.<log>.<channel> = {value, std_error (null: not determined),
// determined, held_out} [rad], for the logs with fitted encoder offsets
// (offsets.h): the training logs' from the fit, the held-out logs' fitted
// on the whole log in x0-window-long windows with a state each
// (EstimateInitialState, fit.h), their std error conditional on the fitted
// parameters.
json OffsetsJson(const IdentifyResult& r) {
  json out = json::object();
  for (const LogEstimate& le : r.fit.logs) {
    json lj = json::object();
    for (int c = 0; c < kNx; ++c) {
      if (!le.offset_fitted[c]) continue;
      lj[StateName(c)] = {{"value", Num(le.offset[c])},
                          {"std_error", le.offset_determined[c] ? Num(le.offset_std_error[c]) : json(nullptr)},
                          {"determined", le.offset_determined[c]},
                          {"held_out", false},
                          {"unit", "rad"}};
    }
    if (!lj.empty()) out[le.name] = lj;
  }
  for (const LogValidation& v : r.validation) {
    if (!v.held_out) continue;
    json lj = json::object();
    for (int c = 0; c < kNx; ++c) {
      if (!v.offset_fitted[c]) continue;
      const bool determined = std::isfinite(v.offset_std_error[c]);
      lj[StateName(c)] = {{"value", Num(v.offset[c])},
                          {"std_error", Num(v.offset_std_error[c])},
                          {"determined", determined},
                          {"held_out", true},
                          {"estimated_on", v.x0_source},
                          {"std_error_note", "conditional on the fitted parameters"},
                          {"unit", "rad"}};
    }
    if (!lj.empty()) out[v.name] = lj;
  }
  return out;
}

bool HasSpeedScale(const FitResult& fit) {
  for (int c = 0; c < kNx; ++c) {
    if (fit.speed_scale_fitted[c]) return true;
  }
  return false;
}

// speed_scale.<channel> = {value, std (null: not determined), determined,
// start, unit} (`fit_speed_scale`, speed_scale.h): rad/s = value x logged.
json SpeedScaleJson(const IdentifyResult& r) {
  json out = json::object();
  for (int c = 0; c < kNx; ++c) {
    if (!r.fit.speed_scale_fitted[c]) continue;
    const bool det = r.fit.speed_scale_determined[c] && r.fit.ok();
    out[StateName(c)] = {{"value", Num(r.fit.speed_scale[c])},
                         {"std", det ? Num(r.fit.speed_scale_std_error[c]) : json(nullptr)},
                         {"determined", det},
                         {"start", Num(r.fit.speed_scale_start[c])},
                         {"unit", "rad/s per logged unit"}};
  }
  if (r.speed_scale_searched) {
    out["init_search"] = {{"candidates", r.speed_scale_search.candidates},
                          {"criterion", Num(r.speed_scale_search.criterion)},
                          {"seconds", Num(r.speed_scale_search.seconds)}};
    // The rotor equations' coupling estimate per channel (speed_scale.h
    // EstimateScaleFromCoupling); used: it is the start (no search).
    json coupling = json::object();
    for (int c = 0; c < kNx; ++c) {
      if (!r.fit.speed_scale_fitted[c]) continue;
      const CouplingScale& k = r.speed_scale_search.coupling[c];
      json e = {{"used", r.speed_scale_search.from_coupling[c]}, {"windows", k.equations}};
      e["scale"] = k.ok ? Num(k.scale) : json(nullptr);
      e["relative_std"] = k.ok ? Num(k.relative_std) : json(nullptr);
      if (!k.ok) e["why"] = k.why;
      coupling[StateName(c)] = e;
    }
    out["init_search"]["coupling"] = coupling;
  }
  return out;
}

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::vector<std::string> Names(const std::vector<int>& idx) {
  std::vector<std::string> out;
  for (int i : idx) out.push_back(ParameterTable()[i].name);
  return out;
}

bool Contains(const std::vector<int>& v, int x) {
  for (int y : v) {
    if (y == x) return true;
  }
  return false;
}

int FreePosition(const FitResult& fit, int i) {
  for (size_t q = 0; q < fit.free.size(); ++q) {
    if (fit.free[q] == i) return static_cast<int>(q);
  }
  return -1;
}

json Matrix(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (int r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(Num(m(r, c)));
    rows.push_back(row);
  }
  return rows;
}

json StateJson(const StateVector& x) {
  json j = json::object();
  for (int i = 0; i < kNx; ++i) j[StateName(i)] = Num(x(i));
  return j;
}

const LogValidation* FindValidation(const IdentifyResult& r, const std::string& name) {
  for (const LogValidation& v : r.validation) {
    if (v.name == name) return &v;
  }
  return nullptr;
}

PlotLine Line(const std::string& csv, int x, int y, const std::string& title,
              const std::string& style) {
  PlotLine l;
  l.data_file = csv;
  l.x_column = x;
  l.y_column = y;
  l.title = title;
  l.style = style;
  return l;
}

std::string FileStem(const std::string& name) {
  std::string s = name;
  if (s.size() > 4 && s.compare(s.size() - 4, 4, ".csv") == 0) s.resize(s.size() - 4);
  for (char& c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '-' || c == '_';
    if (!ok) c = '_';
  }
  return s;
}

json CorrelationJson(const Correlation& c) {
  json values = json::array();
  for (double v : c.values) values.push_back(Num(v));
  json j = {{"defined", c.defined}, {"lags", c.lags}};
  j["values"] = c.defined ? values : json(nullptr);
  j["max_abs"] = c.defined ? Num(c.max_abs) : json(nullptr);
  j["max_lag"] = c.max_lag;
  j["lags_outside"] = c.lags_outside;
  j["pass"] = c.pass;
  return j;
}

std::string ChannelList(const std::vector<int>& channels) {
  std::string s;
  for (int c : channels) s += std::string(s.empty() ? "" : ", ") + StateName(c);
  return s;
}

}  // namespace

std::string ResidualSummary(const IdentifyResult& r) {
  if (r.residual_tests.empty()) return "no residual tests (the fit did not converge)";
  if (r.missed_channels.empty()) {
    return "residuals white and uncorrelated with the inputs on every fitted channel: the noise, "
           "not the model structure, limits the fit";
  }
  return "the model misses " + ChannelList(r.missed_channels) +
         ": their residuals are correlated (with themselves or the inputs) beyond the 99 % "
         "simultaneous band; the model structure or a local minimum of the fit, not the noise, "
         "limits the fit there (a fit from another start that ends at a lower cost tells them "
         "apart)";
}

std::string IdentifyReportJson(const IdentifyResult& r, const IdentifyOptions& options,
                               const std::vector<IdentifyLog>& train,
                               const std::vector<IdentifyLog>& validate,
                               const ReportContext& context) {
  const FitResult& fit = r.fit;
  json j;
  j["status"] = r.ok ? "ok" : "failed";
  j["message"] = r.message;
  j["fit_status"] = FitStatusName(fit.status);
  j["inputs"] = {{"params", context.params_path},
                 {"logs", context.train_paths},
                 {"validate", context.validate_paths}};
  const FitOptions fo = EffectiveFitOptions(options);
  json noise = json::object();
  for (int c = 0; c < kNx; ++c) {
    if (fo.noise_sigma[c] > 0) noise[StateName(c)] = fo.noise_sigma[c];
  }
  json quant = json::object();
  for (int c = 0; c < kNx; ++c) {
    if (fo.quantization[c] > 0) quant[StateName(c)] = fo.quantization[c];
  }
  json first_stage_hold = json::array();
  for (int i : fo.first_stage_hold) first_stage_hold.push_back(ParameterTable()[i].name);
  j["options"] = {{"segment_seconds", fo.segment_seconds},
                  {"substeps", fo.substeps},
                  {"threads", fo.num_threads},
                  {"max_iterations", fo.max_iterations},
                  {"loss", LossTypeName(fo.loss)},
                  {"loss_scale", fo.loss_scale},
                  {"linear_solver", LinearSolverName(fo.linear_solver)},
                  {"noise", noise},
                  {"quantization", quant},
                  {"continuity_sigma_ratio", fo.continuity_sigma_ratio},
                  {"loose_continuity_ratio", r.loose_continuity_ratio},
                  {"first_stage_hold", first_stage_hold},
                  {"identifiability_threshold", fo.identifiability_threshold},
                  {"auto_fix", options.auto_fix},
                  {"x0_window_seconds", options.x0_window_seconds},
                  {"prediction_horizon_seconds", options.prediction_horizon_seconds},
                  {"init", InitKindName(options.init)}};
  // Where the fit started: the parameter file, or the start computed from
  // the logs (--init auto, initial_estimate.h).
  j["init"] = InitKindName(r.init);
  if (r.init == InitKind::kAuto) {
    const InitialEstimate& ie = r.init_estimate;
    json start = json::object();
    for (int i : ie.estimated) start[ParameterTable()[i].name] = Num(ie.start[i]);
    for (int i : ie.kept) start[ParameterTable()[i].name] = Num(ie.start[i]);
    json rms = json::object();
    static const char* const kRows[4] = {"pitch", "yaw", "main_rotor", "tail_rotor"};
    for (int k = 0; k < 4; ++k) rms[kRows[k]] = Num(ie.equation_rms[k]);
    j["init_estimate"] = {{"start", start},
                          {"kept_from_params", Names(ie.kept)},
                          {"equation_rms", rms},
                          {"samples", ie.num_samples},
                          {"iterations", ie.iterations},
                          {"seconds", Num(ie.seconds)},
                          {"smoothing_seconds", Num(r.init_estimate.smoothing_sigma)},
                          {"smoothing_tried", r.init_smoothing_tried},
                          {"yaw_inertia_split_from_params", ie.yaw_inertia_split_from_params}};
  }

  // Parameters.
  json params = json::object();
  const bool analysed = fit.ok() && fit.singular_values.size() > 0;
  for (int i = 0; i < kNumParameters; ++i) {
    if (!fit.start.structure.IsActive(i)) continue;  // not in this model (kum of a torque model)
    const ParameterInfo& info = ParameterTable()[i];
    const int q = FreePosition(fit, i);
    const bool free = q >= 0;
    // Failed fit: no estimate is reported as confident.
    json p;
    p["estimate"] = Num(fit.estimate[i]);
    p["initial"] = Num(r.initial[i]);
    if (r.init == InitKind::kAuto) p["auto_start"] = Num(r.init_estimate.start[i]);
    p["unit"] = info.unit;
    p["free"] = free;
    p["lower"] = Num(fit.spec.lower[i]);
    p["upper"] = Num(fit.spec.upper[i]);
    p["auto_fixed"] = Contains(r.auto_fixed, i);
    if (!free) {
      // Held at the given value: no uncertainty is estimated for it.
      p["identifiable"] = nullptr;
      p["std_error"] = 0.0;
      p["ci95"] = {fit.estimate[i], fit.estimate[i]};
      p["relative_std_error"] = 0.0;
      p["at_bound"] = false;
    } else {
      const bool ident = analysed && fit.IsIdentifiable(i);
      const double se = analysed ? fit.std_error[q] : NAN;
      p["identifiable"] = analysed ? json(ident) : json(nullptr);
      p["std_error"] = ident ? Num(se) : json(nullptr);
      if (ident && std::isfinite(se)) {
        // Clipped to the bounds: the interval never leaves the physical domain.
        p["ci95"] = {std::max(fit.spec.lower[i], fit.estimate[i] - kZ95 * se),
                     std::min(fit.spec.upper[i], fit.estimate[i] + kZ95 * se)};
      } else {
        p["ci95"] = nullptr;
      }
      p["relative_std_error"] = analysed ? Num(fit.relative_std_error[q]) : json(nullptr);
      p["at_bound"] = Contains(fit.at_bound, i);
    }
    params[info.name] = p;
  }
  j["parameters"] = params;
  j["free_parameters"] = Names(fit.free);
  j["covariance"] = analysed ? Matrix(fit.covariance) : json(nullptr);
  j["correlation"] = analysed ? Matrix(fit.correlation) : json(nullptr);
  j["covariance_info"] = {{"ok", fit.covariance_info.ok},
                          {"algorithm", fit.covariance_info.algorithm},
                          {"conditional_on", Names(fit.covariance_info.conditional_on)},
                          {"message", fit.covariance_info.message},
                          {"residual_variance", Num(fit.residual_variance)},
                          {"dof", fit.dof}};
  json sv = json::array();
  for (int k = 0; k < fit.singular_values.size(); ++k) sv.push_back(Num(fit.singular_values(k)));
  j["singular_values"] = sv;
  json nds = json::array();
  for (const NullDirection& nd : fit.null_directions) {
    json comp = json::object();
    for (const auto& [i, v] : nd.dominant) comp[ParameterTable()[i].name] = Num(v);
    nds.push_back({{"singular_value", Num(nd.singular_value)},
                   {"relative_std", Num(nd.relative_std)},
                   {"parameters", comp},
                   {"suggest_fix", ParameterTable()[nd.suggest_fix].name}});
  }
  j["null_directions"] = nds;
  j["unidentifiable"] = Names(fit.unidentifiable);
  j["auto_fixed"] = Names(r.auto_fixed);

  // Validation and per-log details.
  json fitp = json::object(), rmse = json::object(), logs = json::object();
  json pfitp = json::object(), prmse = json::object(), free_run = json::object();
  json plimit = json::object();  // noise_limited_fit_percent: a perfect model's fit %
  auto add_log = [&](const IdentifyLog& l, bool held_out, const LogEstimate* est) {
    json lj;
    lj["role"] = held_out ? "validate" : "train";
    lj["source"] = l.log.source;
    // What was read: a CSV file, or a MAT file's version and the variable
    // (and column) of each log column.
    json origin = {{"format", l.log.origin.format}};
    if (l.log.origin.format == "mat") {
      origin["version"] = l.log.origin.version;
      json vars = json::object();
      for (const auto& [column, variable] : l.log.origin.variables) vars[column] = variable;
      origin["variables"] = vars;
    }
    lj["origin"] = origin;
    lj["rows"] = l.log.size();
    lj["duration"] = Num(l.log.t.back() - l.log.t.front());
    json ch = json::array();
    for (int c = 0; c < kNx; ++c) {
      if (l.log.measured[c] && options.fit.use_channel[c]) ch.push_back(StateName(c));
    }
    lj["channels"] = ch;
    if (est) {
      json nj = json::object(), rj = json::object();
      for (int c = 0; c < kNx; ++c) {
        if (!est->channels[c]) continue;
        nj[StateName(c)] = {{"value", Num(est->sigma[c])}, {"estimated", est->sigma_estimated[c]}};
        rj[StateName(c)] = Num(est->residual_rms[c]);
      }
      lj["noise_sigma"] = nj;
      lj["residual_rms"] = rj;
      lj["segments"] = est->segment_states.size();
      lj["max_continuity_defect"] = Num(est->max_continuity_defect);
    }
    const LogValidation* v = FindValidation(r, l.name);
    if (v) {
      lj["x0"] = StateJson(v->x0);
      lj["x0_source"] = v->x0_source;
      lj["simulation"] = v->simulation.outcome.ok() ? std::string("ok") : v->simulation.outcome.message;
      json fr = {{"diverged", v->divergence.diverged}};
      if (v->divergence.diverged) {
        fr["at_s"] = Num(v->divergence.at_s);
        fr["reason"] = v->divergence.reason;
      }
      free_run[l.name] = fr;
      if (v->ok()) {
        json fj = json::object(), ej = json::object();
        for (const ChannelScore& s : v->scores) {
          fj[StateName(s.channel)] = Num(s.fit_percent);
          ej[StateName(s.channel)] = Num(s.rmse);
        }
        fitp[l.name] = fj;
        rmse[l.name] = ej;
      }
      const KStepPrediction& kp = v->prediction;
      json pj = {{"ok", kp.ok},
                 {"horizon_seconds", Num(kp.horizon_seconds)},
                 {"windows", kp.window_starts.size()},
                 {"state_estimate", "x(t_w - S) fitted on the past window [t_w - S, t_w), "
                                    "parameters fixed, then integrated to t_w; the first "
                                    "window from " + v->x0_source}};
      if (!kp.ok) pj["message"] = kp.message;
      lj["prediction"] = pj;
      if (kp.ok) {
        json fj = json::object(), ej = json::object(), cj = json::object();
        for (const ChannelScore& s : kp.scores) {
          fj[StateName(s.channel)] = Num(s.fit_percent);
          ej[StateName(s.channel)] = Num(s.rmse);
          cj[StateName(s.channel)] = Num(s.noise_limited_fit_percent);
        }
        pfitp[l.name] = fj;
        prmse[l.name] = ej;
        plimit[l.name] = cj;
      }
    } else if (est) {
      lj["x0"] = StateJson(est->x0);
      lj["x0_source"] = "fit";
    }
    logs[l.name] = lj;
  };
  for (size_t l = 0; l < train.size(); ++l) {
    add_log(train[l], false, l < fit.logs.size() ? &fit.logs[l] : nullptr);
  }
  for (const IdentifyLog& l : validate) add_log(l, true, nullptr);
  j["fit_percent"] = fitp;
  j["rmse"] = rmse;
  j["free_run"] = free_run;
  json rt = json::object();
  for (const LogResidualTests& lt : r.residual_tests) {
    json lj = json::object();
    for (const ChannelResidualTest& t : lt.channels) {
      json cross = json::object();
      for (int u = 0; u < kNu; ++u) cross[InputName(u)] = CorrelationJson(t.cross[u]);
      lj[StateName(t.channel)] = {{"samples", t.samples},
                                  {"band", Num(t.band)},
                                  {"band_simultaneous", Num(t.band_simultaneous)},
                                  {"autocorrelation", CorrelationJson(t.autocorrelation)},
                                  {"cross_correlation", cross},
                                  {"pass", t.pass}};
    }
    rt[lt.name] = lj;
  }
  j["residual_tests"] = rt;
  std::vector<std::string> missed;
  for (int c : r.missed_channels) missed.push_back(StateName(c));
  j["residual_summary"] = {{"missed_channels", missed},
                           {"max_lag", options.residual.max_lag},
                           {"residuals", "y - y_hat of the converged fit on the training logs"},
                           {"message", ResidualSummary(r)}};
  j["prediction_fit_percent"] = pfitp;
  j["prediction_rmse"] = prmse;
  j["noise_limited_fit_percent"] = plimit;
  j["logs"] = logs;
  j["offsets"] = OffsetsJson(r);
  if (HasSpeedScale(r.fit)) j["speed_scale"] = SpeedScaleJson(r);

  json rounds = json::array();
  for (const FitRound& fr : r.rounds) {
    rounds.push_back({{"iterations", fr.iterations},
                      {"final_cost", Num(fr.final_cost)},
                      {"status", FitStatusName(fr.status)},
                      {"unidentifiable", Names(fr.unidentifiable)},
                      {"fixed_after", Names(fr.fixed_after)}});
  }
  j["solver"] = {{"iterations", fit.solver.iterations},
                 {"termination", fit.solver.termination},
                 {"message", fit.solver.message},
                 {"seconds", Num(fit.solver.seconds)},
                 {"analysis_seconds", Num(fit.solver.analysis_seconds)},
                 {"covariance_seconds", Num(fit.solver.covariance_seconds)},
                 {"initial_cost", Num(fit.solver.initial_cost)},
                 {"recentring", RecentringName(fit.solver.recentring)},
                 {"recentring_iterations", fit.solver.recentring_iterations},
                 {"final_cost", Num(fit.solver.final_cost)},
                 {"rounds", rounds},
                 {"linear_solver", fit.solver.linear_solver},
                 {"residuals", fit.solver.num_residuals},
                 {"parameters", fit.solver.num_parameters}};
  const AnchorFit& af = r.anchor_fit;
  j["solver"]["anchor_fit"] = {{"used", af.used},
                               {"ok", af.ok},
                               {"held", "a1"},
                               {"status", af.used ? json(FitStatusName(af.status)) : json(nullptr)},
                               {"iterations", af.iterations},
                               {"seconds", Num(af.seconds)},
                               {"torque_scale", Num(af.scale)},
                               {"message", af.message}};
  const ContinuationRetry& cr = r.continuation_retry;
  j["solver"]["continuation_retry"] = {
      {"tried", cr.tried},
      {"kept", cr.kept},
      {"stiff_status", cr.tried ? json(FitStatusName(cr.stiff_status)) : json(nullptr)},
      {"stiff_final_cost", cr.tried ? Num(cr.stiff_cost) : json(nullptr)},
      {"stiff_residual_variance",
       cr.tried && cr.stiff_status == FitStatus::kConverged ? Num(cr.stiff_residual_variance)
                                                            : json(nullptr)},
      {"stiff_iterations", cr.stiff_iterations},
      {"retry_status", cr.tried ? json(FitStatusName(cr.retry_status)) : json(nullptr)},
      {"retry_final_cost", cr.tried ? Num(cr.retry_cost) : json(nullptr)}};
  j["warnings"] = r.warnings;
  return j.dump(2) + "\n";
}

namespace {

// Whether any training log has a fitted encoder offset (offsets.h).
bool HasOffsets(const FitResult& fit) {
  for (const LogEstimate& le : fit.logs) {
    for (int c = 0; c < kNx; ++c) {
      if (le.offset_fitted[c]) return true;
    }
  }
  return false;
}

// "2 encoder offsets fitted (2 determined)": the summary line's part.
std::string OffsetsSummary(const FitResult& fit) {
  int n = 0, determined = 0;
  for (const LogEstimate& le : fit.logs) {
    for (int c = 0; c < kNx; ++c) {
      if (!le.offset_fitted[c]) continue;
      ++n;
      determined += le.offset_determined[c] ? 1 : 0;
    }
  }
  return std::to_string(n) + " encoder offsets fitted (" + std::to_string(determined) +
         " determined)";
}

// The offsets' table (a Markdown table in the text summary).
std::string OffsetsTable(const IdentifyResult& r) {
  std::ostringstream out;
  out << "\nencoder offsets [rad] (y_logged = x + offset; a held-out log's fitted on the whole "
         "log in --x0-window windows with a state each, parameters fixed, its std error "
         "conditional on them):\n"
      << "| log | channel | offset | std error |\n|---|---|---|---|\n";
  auto row = [&](const std::string& log, int c, double value, bool determined, double se) {
    out << "| " << log << " | " << StateName(c) << " | " << Fmt("%.6g", value) << " | "
        << (determined ? Fmt("%.3g", se) : "not determined") << " |\n";
  };
  for (const LogEstimate& le : r.fit.logs) {
    for (int c = 0; c < kNx; ++c) {
      if (le.offset_fitted[c]) row(le.name, c, le.offset[c], le.offset_determined[c], le.offset_std_error[c]);
    }
  }
  for (const LogValidation& v : r.validation) {
    for (int c = 0; c < kNx; ++c) {
      if (v.held_out && v.offset_fitted[c]) {
        row(v.name + " (held out)", c, v.offset[c], std::isfinite(v.offset_std_error[c]),
            v.offset_std_error[c]);
      }
    }
  }
  return out.str();
}

// The speed scales' table (`fit_speed_scale`).
std::string SpeedScaleTable(const IdentifyResult& r) {
  std::ostringstream out;
  out << "\nrotor-speed scales (rad/s = scale x logged value; shared by every log):\n"
      << "| channel | start | scale | std error |\n|---|---|---|---|\n";
  for (int c = 0; c < kNx; ++c) {
    if (!r.fit.speed_scale_fitted[c]) continue;
    out << "| " << StateName(c) << " | " << Fmt("%.6g", r.fit.speed_scale_start[c]) << " | "
        << Fmt("%.6g", r.fit.speed_scale[c]) << " | "
        << (r.fit.speed_scale_determined[c] ? Fmt("%.3g", r.fit.speed_scale_std_error[c])
                                            : "not determined")
        << " |\n";
  }
  return out.str();
}

}  // namespace

std::string AnglesOnlyFarStartHint() {
  return "hint: from a far start on angles-only logs, --loose-continuity 1 --first-stage-fix "
         "a2,a3,ktm,ktt,kg,a6,a7 --max-iterations 3000 has reached the optimum where this retry "
         "did not (docs/identify.md \"Angles-only logs from a parameter file\")";
}

std::string IdentifyReportText(const IdentifyResult& r, const IdentifyOptions& options) {
  const FitResult& fit = r.fit;
  std::ostringstream out;
  if (std::isfinite(fit.solver.initial_cost)) {
    out << "trms identify: " << FitStatusName(fit.status) << " after " << fit.solver.iterations
        << " iterations (" << Fmt("%.2f", fit.solver.seconds) << " s), cost "
        << Fmt("%.6g", fit.solver.initial_cost) << " -> " << Fmt("%.6g", fit.solver.final_cost);
  } else {
    out << "trms identify: " << FitStatusName(fit.status) << " before its first iteration (no cost "
        << "evaluated at the start)";
  }
  if (r.rounds.size() > 1) out << ", " << r.rounds.size() << " rounds (--auto-fix)";
  if (fit.solver.recentring == Recentring::kRepeated) {
    out << "; repeated from its estimate (far from the start), "
        << fit.solver.recentring_iterations << " of the iterations";
  } else if (fit.solver.recentring == Recentring::kRepeatFailed) {
    out << "; its repeat from the estimate (far from the start) did not converge";
  }
  if (r.anchor_fit.ok) {
    out << "; started from a fit with a1 held (" << r.anchor_fit.iterations << " iterations, "
        << Fmt("%.2f", r.anchor_fit.seconds) << " s; torque constants x "
        << Fmt("%.4g", r.anchor_fit.scale) << " to the file's b2)";
  } else if (r.anchor_fit.used) {
    out << "; " << r.anchor_fit.message << " (not used)";
  }
  if (HasOffsets(fit)) out << ", " << OffsetsSummary(fit);
  const FitOptions fo = EffectiveFitOptions(options);
  if (r.loose_continuity_ratio > 0 || !fo.first_stage_hold.empty()) {
    out << "; continuation:";
    if (!fo.first_stage_hold.empty()) {
      std::string names;
      for (int i : fo.first_stage_hold) names += std::string(names.empty() ? "" : ",") + ParameterTable()[i].name;
      out << " " << names << " held first";
    }
    if (r.loose_continuity_ratio > 0) {
      out << (fo.first_stage_hold.empty() ? "" : ",") << " continuity loose ("
          << Fmt("%.3g", r.loose_continuity_ratio) << " sigma) then "
          << Fmt("%.3g", fo.continuity_sigma_ratio) << " sigma";
    }
  }
  const ContinuationRetry& cr = r.continuation_retry;
  if (cr.tried) {
    out << "; no rotor speed in the logs and the stiff fit " << FitStatusName(cr.stiff_status)
        << " at cost " << Fmt("%.6g", cr.stiff_cost);
    if (cr.stiff_status == FitStatus::kConverged) {
      out << " (s^2 " << Fmt("%.3g", cr.stiff_residual_variance) << ")";
    }
    out << ": repeated with --loose-continuity " << Fmt("%.3g", kAutoLooseContinuity) << ", "
        << (cr.kept ? "kept" : "not kept") << " (" << FitStatusName(cr.retry_status) << " at cost "
        << Fmt("%.6g", cr.retry_cost) << ")";
  }
  out << "\n";
  if (!r.ok) out << "FAILED: " << r.message << "\n";
  if (!r.ok && cr.tried) out << AnglesOnlyFarStartHint() << "\n";
  const bool analysed = fit.ok() && fit.singular_values.size() > 0;
  if (analysed) {
    out << "residual variance s^2 = " << Fmt("%.4g", fit.residual_variance) << " (dof " << fit.dof
        << "); covariance: " << (fit.covariance_info.ok ? fit.covariance_info.algorithm : "none");
    if (!fit.covariance_info.message.empty()) out << " (" << fit.covariance_info.message << ")";
    out << "\n\n";
  }
  char line[256];
  std::snprintf(line, sizeof line, "%-6s %-8s %13s %13s %11s  %-29s %8s\n", "param", "unit",
                "initial", "estimate", "std error", "95% interval", "rel.se");
  out << line;
  for (int i = 0; i < kNumParameters; ++i) {
    if (!fit.start.structure.IsActive(i)) continue;  // not in this model
    const ParameterInfo& info = ParameterTable()[i];
    const int q = FreePosition(fit, i);
    std::string tail;
    if (q < 0) {
      tail = Contains(r.auto_fixed, i) ? "fixed by --auto-fix" : "fixed";
      std::snprintf(line, sizeof line, "%-6s %-8s %13.6g %13.6g %11s  %s\n", info.name, info.unit,
                    r.initial[i], fit.estimate[i], "", tail.c_str());
    } else if (!analysed) {
      std::snprintf(line, sizeof line, "%-6s %-8s %13.6g %13s\n", info.name, info.unit,
                    r.initial[i], "(no fit)");
    } else if (!fit.IsIdentifiable(i)) {
      std::snprintf(line, sizeof line, "%-6s %-8s %13.6g %13s %11s  %-29s %8s\n", info.name,
                    info.unit, r.initial[i], "--", "--", "NOT DETERMINED by these logs",
                    std::isfinite(fit.relative_std_error[q])
                        ? Fmt("%.0f%%", 100 * fit.relative_std_error[q]).c_str()
                        : "inf");
    } else {
      const double se = fit.std_error[q];
      const double lo = std::max(fit.spec.lower[i], fit.estimate[i] - kZ95 * se);
      const double hi = std::min(fit.spec.upper[i], fit.estimate[i] + kZ95 * se);
      std::string ci = std::isfinite(se) ? "[" + Fmt("%.6g", lo) + ", " + Fmt("%.6g", hi) + "]"
                                         : "(no covariance)";
      std::snprintf(line, sizeof line, "%-6s %-8s %13.6g %13.6g %11.3g  %-29s %7.2g%%%s\n",
                    info.name, info.unit, r.initial[i], fit.estimate[i], se, ci.c_str(),
                    100 * fit.relative_std_error[q], Contains(fit.at_bound, i) ? " at bound" : "");
    }
    out << line;
  }
  if (HasOffsets(fit) && analysed) out << OffsetsTable(r);
  if (HasSpeedScale(fit) && analysed) out << SpeedScaleTable(r);
  if (fit.singular_values.size() > 0) {
    out << "\nsingular values of the scaled Jacobian (states profiled out):";
    for (int k = 0; k < fit.singular_values.size(); ++k) {
      out << (k % 8 == 0 ? "\n  " : " ") << Fmt("%.3g", fit.singular_values(k));
    }
    out << "\n";
    if (fit.null_directions.empty()) {
      out << "no near-null direction: every free parameter is determined (relative std error <= "
          << Fmt("%.3g", options.fit.identifiability_threshold) << ")\n";
    } else {
      out << "near-null directions (not determined by these logs):\n";
      for (const NullDirection& nd : fit.null_directions) {
        out << "  sv " << Fmt("%.3g", nd.singular_value) << ", relative std "
            << (std::isfinite(nd.relative_std) ? Fmt("%.3g", nd.relative_std) : "inf") << ":";
        for (const auto& [i, v] : nd.dominant) out << " " << Fmt("%+.2f", v) << " " << ParameterTable()[i].name;
        out << "  -> suggest fixing " << ParameterTable()[nd.suggest_fix].name << "\n";
      }
    }
  }
  if (!r.validation.empty()) {
    out << "\nvalidation: fit % = 100 (1 - |y - y_sim| / |y - mean y|); free run (CVODE from x0) and "
        << Fmt("%g", options.prediction_horizon_seconds)
        << " s prediction (restarted every " << Fmt("%g", options.prediction_horizon_seconds)
        << " s from the state fitted on the past window)\n";
    for (const LogValidation& v : r.validation) {
      out << "  " << v.name << (v.held_out ? " (held out)" : " (training)") << "\n    free run:";
      if (v.divergence.diverged) {
        out << " DIVERGED at t = " << Fmt("%.3f", v.divergence.at_s) << " s ("
            << v.divergence.reason << ")";
      } else {
        for (const ChannelScore& s : v.scores) {
          out << " " << StateName(s.channel) << " "
              << (std::isfinite(s.fit_percent) ? Fmt("%.2f%%", s.fit_percent) : "n/a");
        }
      }
      out << "\n    " << Fmt("%g", v.prediction.horizon_seconds) << " s prediction:";
      if (!v.prediction.ok) {
        out << " failed: " << v.prediction.message;
      } else {
        for (const ChannelScore& s : v.prediction.scores) {
          out << " " << StateName(s.channel) << " "
              << (std::isfinite(s.fit_percent) ? Fmt("%.2f%%", s.fit_percent) : "n/a");
        }
        out << "\n    a perfect model at the fit's noise levels:";
        for (const ChannelScore& s : v.prediction.scores) {
          out << " " << StateName(s.channel) << " "
              << (std::isfinite(s.noise_limited_fit_percent) ? Fmt("%.2f%%", s.noise_limited_fit_percent)
                                                         : "n/a");
        }
      }
      out << "\n";
    }
  }
  if (!r.residual_tests.empty()) {
    out << "\nresidual tests (fit residuals, lags 1.." << options.residual.max_lag
        << ", 99 % simultaneous band):";
    for (const LogResidualTests& lt : r.residual_tests) {
      out << "\n  " << lt.name << ":";
      for (const ChannelResidualTest& t : lt.channels) {
        double worst = t.autocorrelation.max_abs;
        for (const Correlation& c : t.cross) worst = std::max(worst, c.max_abs);
        out << " " << StateName(t.channel) << " " << (t.pass ? "ok" : "FAIL") << " ("
            << Fmt("%.3f", worst) << "/" << Fmt("%.3f", t.band_simultaneous) << ")";
      }
    }
    out << "\n" << ResidualSummary(r) << "\n";
  }
  if (!r.warnings.empty()) {
    out << "\nwarnings:\n";
    for (const std::string& w : r.warnings) out << "  - " << w << "\n";
  }
  return out.str();
}

std::vector<std::string> WriteIdentifyPlots(const IdentifyResult& r,
                                            const std::vector<IdentifyLog>& train,
                                            const std::vector<IdentifyLog>& validate,
                                            const std::string& dir) {
  MakeDirectories(dir);
  std::vector<std::string> pngs;
  auto plot = [&](const IdentifyLog& l) {
    const LogValidation* v = FindValidation(r, l.name);
    if (!v) return;
    const KStepPrediction& kp = v->prediction;
    // The channels scored by either comparison.
    std::vector<int> channels;
    for (int c = 0; c < kNx; ++c) {
      bool scored = false;
      for (const ChannelScore& s : v->scores) scored = scored || s.channel == c;
      for (const ChannelScore& s : kp.scores) scored = scored || s.channel == c;
      if (scored) channels.push_back(c);
    }
    if (channels.empty()) return;
    auto score_of = [](const std::vector<ChannelScore>& scores, int c) {
      for (const ChannelScore& s : scores) {
        if (s.channel == c) return s.fit_percent;
      }
      return std::nan("");
    };
    const std::string stem = dir + "/" + FileStem(l.name) + "_fit";
    const std::string csv = stem + ".csv";
    std::ostringstream data;
    data << "t,tau_m,tau_t";
    for (int c : channels) {
      data << "," << StateName(c) << "," << StateName(c) << "_sim," << StateName(c) << "_pred";
    }
    data << "\n";
    // The free run up to its divergence (empty fields after: gnuplot's missing data).
    size_t free_end = v->simulation.x.size();
    if (v->divergence.diverged) {
      free_end = 0;
      while (free_end < v->simulation.x.size() && l.log.t[free_end] < v->divergence.at_s) ++free_end;
    }
    char buf[64];
    for (size_t k = 0; k < l.log.size(); ++k) {
      std::snprintf(buf, sizeof buf, "%.10g,%.8e,%.8e", l.log.t[k], l.log.u[k](0), l.log.u[k](1));
      data << buf;
      for (int c : channels) {
        std::snprintf(buf, sizeof buf, ",%.10e", l.log.x[k](c));
        data << buf;
        if (k < free_end) {
          std::snprintf(buf, sizeof buf, ",%.10e", v->simulation.x[k](c));
          data << buf;
        } else {
          data << ",";
        }
        if (kp.ok) {
          std::snprintf(buf, sizeof buf, ",%.10e", kp.x[k](c));
          data << buf;
        } else {
          data << ",";
        }
      }
      data << "\n";
    }
    WriteFileAtomically(csv, data.str());
    Figure fig;
    fig.title = "trms identify: " + l.name + (v->held_out ? " (held out)" : " (training)") +
                ", measured vs free run and " + Fmt("%g", kp.horizon_seconds) +
                " s prediction of the fitted model";
    int col = 4;
    auto pct = [](double f) { return std::isfinite(f) ? Fmt("%.1f%%", f) : std::string("n/a"); };
    for (int c : channels) {
      PlotPanel panel;
      panel.ylabel = std::string(StateName(c)) + " [" + StateUnit(c) + "]";
      panel.lines.push_back(Line(csv, 1, col, "measured", "lines lc rgb 'gray50'"));
      if (free_end > 0) {
        panel.lines.push_back(
            Line(csv, 1, col + 1,
                 v->divergence.diverged
                     ? "free run (diverged at " + Fmt("%.2f", v->divergence.at_s) + " s)"
                     : "free run (fit " + pct(score_of(v->scores, c)) + ")",
                 "lines lw 1 lc rgb 'red'"));
      }
      if (kp.ok) {
        panel.lines.push_back(Line(csv, 1, col + 2,
                                   Fmt("%g", kp.horizon_seconds) + " s prediction (fit " +
                                       pct(score_of(kp.scores, c)) + ")",
                                   "lines lw 2 lc rgb 'blue'"));
      }
      fig.panels.push_back(panel);
      col += 3;
    }
    PlotPanel inputs;
    inputs.ylabel = "torque [N m]";
    inputs.lines.push_back(Line(csv, 1, 2, "tau_m", "lines"));
    inputs.lines.push_back(Line(csv, 1, 3, "tau_t", "lines"));
    fig.panels.push_back(inputs);
    const std::string png = stem + ".png";
    RenderFigure(fig, png);
    pngs.push_back(png);
  };
  for (const IdentifyLog& l : train) plot(l);
  for (const IdentifyLog& l : validate) plot(l);
  // Residual tests: per training log, per channel the autocorrelation and the
  // cross-correlations with the inputs against the 99 % bands.
  for (const LogResidualTests& lt : r.residual_tests) {
    if (lt.channels.empty()) continue;
    const int M = static_cast<int>(lt.channels.front().autocorrelation.lags.size()) - 1;
    if (M < 1) continue;
    const std::string stem = dir + "/" + FileStem(lt.name) + "_resid";
    const std::string csv = stem + ".csv";
    std::ostringstream data;
    data << "lag";
    for (const ChannelResidualTest& t : lt.channels) {
      const std::string ch = StateName(t.channel);
      data << "," << ch << "_auto," << ch << "_x_tau_m," << ch << "_x_tau_t";
    }
    data << "\n";
    char buf[64];
    for (int lag = -M; lag <= M; ++lag) {
      data << lag;
      for (const ChannelResidualTest& t : lt.channels) {
        const Correlation& a = t.autocorrelation;
        if (lag >= 0 && a.defined && lag < static_cast<int>(a.values.size())) {
          std::snprintf(buf, sizeof buf, ",%.8e", a.values[lag]);
          data << buf;
        } else {
          data << ",";
        }
        for (const Correlation& c : t.cross) {
          const int i = lag + M;
          if (c.defined && i < static_cast<int>(c.values.size())) {
            std::snprintf(buf, sizeof buf, ",%.8e", c.values[i]);
            data << buf;
          } else {
            data << ",";
          }
        }
      }
      data << "\n";
    }
    WriteFileAtomically(csv, data.str());
    Figure fig;
    fig.title = "trms identify: residual tests on " + lt.name +
                " (fit residuals; gray: 99 % bands, per lag inside, simultaneous outside)";
    fig.xlabel = "lag [samples]";
    int col = 2;
    for (const ChannelResidualTest& t : lt.channels) {
      PlotPanel panel;
      panel.ylabel = std::string(StateName(t.channel)) + (t.pass ? " (pass)" : " (FAIL)");
      panel.lines.push_back(Line(csv, 1, col, "autocorrelation", "linespoints pt 7 ps 0.5"));
      panel.lines.push_back(Line(csv, 1, col + 1, "x tau_m", "lines"));
      panel.lines.push_back(Line(csv, 1, col + 2, "x tau_t", "lines"));
      panel.hlines = {t.band, -t.band, t.band_simultaneous, -t.band_simultaneous};
      fig.panels.push_back(panel);
      col += 3;
    }
    const std::string png = stem + ".png";
    RenderFigure(fig, png);
    pngs.push_back(png);
  }
  return pngs;
}

}  // namespace trms
