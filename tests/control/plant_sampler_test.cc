#include "trms/plant_sampler.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../identify/test_util.h"
#include "trms/errors.h"

namespace trms {
namespace plant_sampler_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::TempDir;

nlohmann::json Report(const Eigen::MatrixXd& cov) {
  nlohmann::json j;
  const Parameters p = NominalParameters();
  // Table I's keys: a torque-input model's report has no kum, kut, *_neg.
  for (int i = 0; i < kFirstStructural; ++i) {
    j["parameters"][ParameterTable()[i].name] = {{"estimate", p[i]}, {"free", i == kA1 || i == kB1}};
  }
  j["free_parameters"] = {"a1", "b1"};
  j["covariance"] = {{cov(0, 0), cov(0, 1)}, {cov(1, 0), cov(1, 1)}};
  return j;
}

TEST(PlantSampler, DrawsMatchMeanAndCovariance) {
  TempDir dir;
  Eigen::Matrix2d cov;
  cov << 4e-6, 1e-6, 1e-6, 9e-6;  // std 0.002 and 0.003, correlation 1/6
  const std::string path = dir.Write("r.json", Report(cov).dump());
  const PlantDistribution dist = LoadPlantDistribution(path);
  ASSERT_EQ(dist.free.size(), 2u);
  const int n = 4000;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
  std::vector<Eigen::Vector2d> xs;
  for (int i = 0; i < n; ++i) {
    const PlantDraw d = DrawPlant(dist, 11, i);
    ASSERT_GE(d.attempts, 1);
    xs.emplace_back(d.params.a1, d.params.b1);
    mean += xs.back() / n;
    EXPECT_EQ(d.params.a2, NominalParameters().a2);  // fixed ones untouched
  }
  for (const auto& x : xs) c += (x - mean) * (x - mean).transpose() / (n - 1);
  // Standard errors of the sample mean ~ std / sqrt(n): 3e-5 and 5e-5.
  EXPECT_NEAR(mean(0), 0.0347, 1.5e-4);
  EXPECT_NEAR(mean(1), 0.0408, 2.5e-4);
  EXPECT_NEAR(c(0, 0), cov(0, 0), 0.1 * cov(0, 0));
  EXPECT_NEAR(c(1, 1), cov(1, 1), 0.1 * cov(1, 1));
  EXPECT_NEAR(c(0, 1), cov(0, 1), 0.5e-6);
}

TEST(PlantSampler, DrawDependsOnlyOnSeedAndIndex) {
  TempDir dir;
  const std::string path = dir.Write("r.json", Report(Eigen::Matrix2d::Identity() * 1e-6).dump());
  const PlantDistribution dist = LoadPlantDistribution(path);
  EXPECT_EQ(DrawPlant(dist, 3, 7).params.a1, DrawPlant(dist, 3, 7).params.a1);
  EXPECT_NE(DrawPlant(dist, 3, 7).params.a1, DrawPlant(dist, 3, 8).params.a1);
  EXPECT_NE(DrawPlant(dist, 4, 7).params.a1, DrawPlant(dist, 3, 7).params.a1);
}

TEST(PlantSampler, DrawsStayInTheDomain) {
  TempDir dir;
  // a1's std (0.03) is as large as its value: draws with a1 <= a6 are redrawn.
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  cov(0, 0) = 9e-4;
  const PlantDistribution dist = LoadPlantDistribution(dir.Write("r.json", Report(cov).dump()));
  int redrawn = 0;
  for (int i = 0; i < 200; ++i) {
    const PlantDraw d = DrawPlant(dist, 1, i);
    ASSERT_GE(d.attempts, 1);
    EXPECT_TRUE(ValidateParameters(d.params).empty());
    redrawn += d.attempts > 1;
  }
  EXPECT_GT(redrawn, 10);
}

TEST(PlantSampler, RejectsBadReports) {
  TempDir dir;
  auto expect = [&](const std::string& text, const std::string& part) {
    const std::string path = dir.Write("bad.json", text);
    try {
      LoadPlantDistribution(path);
      ADD_FAILURE() << text;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(path));
      EXPECT_THAT(e.what(), HasSubstr(part));
    }
  };
  expect("{not json", "not valid JSON");
  expect("{}", "parameters");
  nlohmann::json j = Report(Eigen::Matrix2d::Identity() * 1e-6);
  j["parameters"].erase("kg");
  expect(j.dump(), "parameters.kg.estimate");
  j = Report(Eigen::Matrix2d::Identity() * 1e-6);
  j["covariance"] = {{1e-6, 0}};
  expect(j.dump(), "covariance");
  j = Report(Eigen::Matrix2d::Identity() * 1e-6);
  j["covariance"][0][1] = 1.0;
  expect(j.dump(), "not symmetric");
  j = Report(Eigen::Matrix2d::Identity() * 1e-6);
  j["free_parameters"] = {"a1", "zz"};
  expect(j.dump(), "unknown parameter 'zz'");
  j = Report(Eigen::Matrix2d::Identity() * 1e-6);
  j["covariance"][1][1] = nullptr;
  expect(j.dump(), "null");
  j = Report(-Eigen::Matrix2d::Identity() * 1e-6);
  expect(j.dump(), "positive semi-definite");
  j = Report(Eigen::Matrix2d::Identity() * 1e-6);
  j["parameters"]["a1"]["estimate"] = -1.0;
  expect(j.dump(), "a1");
}

}  // namespace
}  // namespace plant_sampler_test
}  // namespace trms
