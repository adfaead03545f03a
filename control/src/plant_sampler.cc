#include "trms/plant_sampler.h"

#include <cmath>
#include <random>

#include <nlohmann/json.hpp>

#include "trms/errors.h"
#include "trms/io.h"
#include "trms/symmetric_eigen.h"

namespace trms {

namespace {

// SplitMix64: decorrelates the per-draw seeds (seed, index).
uint64_t SplitMix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

double Number(const nlohmann::json& j, const std::string& path, const std::string& key) {
  if (!j.is_number()) throw InputError(path + ": " + key + ": expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw InputError(path + ": " + key + ": not finite");
  return v;
}

}  // namespace

PlantDistribution LoadPlantDistribution(const std::string& report_path) {
  const std::string text = ReadFile(report_path);
  CheckNestingDepth(text, report_path, /*yaml=*/false);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for a number beyond double's range.
    throw InputError(report_path + ": not valid JSON: " + Printable(e.what(), 200));
  }
  PlantDistribution dist;
  dist.source = report_path;
  if (!j.is_object() || !j.contains("parameters") || !j["parameters"].is_object()) {
    throw InputError(report_path + ": missing key 'parameters' (expected a trms identify report)");
  }
  dist.estimate = NominalParameters();
  const auto& params = j["parameters"];
  for (int i = 0; i < kNumParameters; ++i) {
    const std::string name = ParameterTable()[i].name;
    // A structural parameter (kum, kut, *_neg) is in the report exactly when
    // the fitted model has it: its presence sets the model's structure.
    if (i >= kFirstStructural) {
      if (!params.contains(name)) continue;
      if (i == kKum || i == kKut) {
        dist.estimate.structure.input = InputKind::kVoltage;
      } else {
        dist.estimate.structure.negative[static_cast<size_t>(i - kKfvNeg)] = true;
      }
    }
    if (!params.contains(name) || !params[name].is_object() || !params[name].contains("estimate")) {
      throw InputError(report_path + ": missing key 'parameters." + name + ".estimate'");
    }
    dist.estimate[i] = Number(params[name]["estimate"], report_path,
                              "parameters." + name + ".estimate");
  }
  if (dist.estimate.structure.input == InputKind::kVoltage &&
      (!params.contains("kum") || !params.contains("kut"))) {
    throw InputError(report_path + ": a voltage-input model needs both 'parameters.kum' and "
                     "'parameters.kut'");
  }
  const auto problems = ValidateParameters(dist.estimate);
  if (!problems.empty()) throw InputError(report_path + ": estimate: " + problems.front());
  if (!j.contains("free_parameters") || !j["free_parameters"].is_array()) {
    throw InputError(report_path + ": missing key 'free_parameters' (a list of names)");
  }
  for (const auto& n : j["free_parameters"]) {
    if (!n.is_string()) throw InputError(report_path + ": free_parameters: expected names");
    const int idx = ParameterIndexOf(n.get<std::string>());
    if (idx < 0) {
      throw InputError(report_path + ": free_parameters: unknown parameter '" +
                       n.get<std::string>() + "'");
    }
    dist.free.push_back(idx);
  }
  const int n = static_cast<int>(dist.free.size());
  if (!j.contains("covariance") || !j["covariance"].is_array() ||
      static_cast<int>(j["covariance"].size()) != n) {
    throw InputError(report_path + ": 'covariance' must be a " + std::to_string(n) + "x" +
                     std::to_string(n) + " matrix (one row per free parameter)");
  }
  dist.covariance.resize(n, n);
  for (int r = 0; r < n; ++r) {
    const auto& row = j["covariance"][r];
    if (!row.is_array() || static_cast<int>(row.size()) != n) {
      throw InputError(report_path + ": covariance row " + std::to_string(r) + ": expected " +
                       std::to_string(n) + " numbers");
    }
    for (int c = 0; c < n; ++c) {
      if (row[c].is_null()) {
        throw InputError(report_path + ": covariance[" + std::to_string(r) + "][" +
                         std::to_string(c) + "] is null (the fit could not determine it; fix "
                         "the unidentifiable parameters and fit again)");
      }
      dist.covariance(r, c) = Number(row[c], report_path,
                                     "covariance[" + std::to_string(r) + "][" +
                                         std::to_string(c) + "]");
    }
  }
  const double asym = (dist.covariance - dist.covariance.transpose()).cwiseAbs().maxCoeff();
  const double scale = dist.covariance.cwiseAbs().maxCoeff();
  if (asym > 1e-8 * (scale > 0 ? scale : 1.0)) {
    throw InputError(report_path + ": covariance is not symmetric");
  }
  // Factor through the eigendecomposition so a PSD (rank-deficient) covariance
  // works too; tiny negative eigenvalues from round-off are clipped to 0.
  if (n > 0) {
    const SymmetricEigen es =
        SymmetricEigenDecomposition(0.5 * (dist.covariance + dist.covariance.transpose()));
    const double tol = 1e-10 * std::max(1e-300, es.values.cwiseAbs().maxCoeff());
    if (es.values.minCoeff() < -1e-6 * std::max(1e-300, es.values.maxCoeff()) &&
        es.values.minCoeff() < -tol) {
      throw InputError(report_path + ": covariance is not positive semi-definite");
    }
    dist.factor = es.vectors *
                  es.values.cwiseMax(0.0).cwiseSqrt().asDiagonal();
  } else {
    dist.factor.resize(0, 0);
  }
  return dist;
}

PlantDraw DrawPlant(const PlantDistribution& dist, uint64_t seed, uint64_t index) {
  std::mt19937_64 rng(SplitMix(SplitMix(seed) ^ index));
  std::normal_distribution<double> normal(0.0, 1.0);
  const int n = static_cast<int>(dist.free.size());
  PlantDraw draw;
  for (draw.attempts = 1; draw.attempts <= 1000; ++draw.attempts) {
    Eigen::VectorXd z(n);
    for (int i = 0; i < n; ++i) z(i) = normal(rng);
    const Eigen::VectorXd delta = n > 0 ? Eigen::VectorXd(dist.factor * z) : Eigen::VectorXd();
    Parameters p = dist.estimate;
    for (int i = 0; i < n; ++i) p[dist.free[i]] += delta(i);
    if (ValidateParameters(p).empty()) {
      draw.params = p;
      return draw;
    }
  }
  draw.params = dist.estimate;
  draw.attempts = -1;
  return draw;
}

}  // namespace trms
