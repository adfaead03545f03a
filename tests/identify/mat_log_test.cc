// The MAT-file log reader and writer (trms/mat_log.h): files made here with
// matio's writing API, as MATLAB and Simulink's To Workspace blocks save them.
#include "trms/mat_log.h"

#include <matio.h>

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "test_util.h"
#include "trms/errors.h"

namespace trms {
namespace mat_log_test {
namespace {

using ::testing::HasSubstr;
using trms::testing::TempDir;

constexpr size_t kN = 50;

// A real N x m double matrix from a column-major vector (matio copies it).
matvar_t* Matrix(const char* name, size_t rows, size_t cols, const std::vector<double>& data) {
  size_t dims[2] = {rows, cols};
  return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                       const_cast<double*>(data.data()), 0);
}

std::vector<double> Time() {
  std::vector<double> t(kN);
  for (size_t k = 0; k < kN; ++k) t[k] = 0.01 * static_cast<double>(k);
  return t;
}
double Tau(size_t k, int j) { return 0.01 * (j + 1) + 1e-4 * static_cast<double>(k); }
double Alpha(size_t k, int i) { return 0.1 * (i + 1) * std::sin(0.05 * static_cast<double>(k)); }

// Columns: t | tau_m tau_t | alpha_v alpha_h.
std::vector<double> Columns(const std::vector<std::function<double(size_t)>>& f) {
  std::vector<double> out;
  for (const auto& c : f) {
    for (size_t k = 0; k < kN; ++k) out.push_back(c(k));
  }
  return out;
}
const auto kT = [](size_t k) { return 0.01 * static_cast<double>(k); };
const auto kTm = [](size_t k) { return Tau(k, 0); };
const auto kTt = [](size_t k) { return Tau(k, 1); };
const auto kAv = [](size_t k) { return Alpha(k, 0); };
const auto kAh = [](size_t k) { return Alpha(k, 1); };

class MatFile {
 public:
  MatFile(const std::string& path, mat_ft version)
      : mat_(Mat_CreateVer(path.c_str(), nullptr, version)) {
    EXPECT_NE(mat_, nullptr);
  }
  ~MatFile() { Mat_Close(mat_); }
  void Add(matvar_t* v) {
    ASSERT_NE(v, nullptr);
    EXPECT_EQ(Mat_VarWrite(mat_, v, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(v);
  }

 private:
  mat_t* mat_;
};

// A struct with the given fields (the struct owns them).
matvar_t* Struct(const char* name, const std::vector<std::pair<const char*, matvar_t*>>& fields,
                 size_t elements = 1) {
  std::vector<const char*> names;
  for (size_t i = 0; i < fields.size() / elements; ++i) names.push_back(fields[i].first);
  size_t dims[2] = {1, elements};
  matvar_t* s = Mat_VarCreateStruct(name, 2, dims, names.data(), static_cast<unsigned>(names.size()));
  for (size_t i = 0; i < fields.size(); ++i) {
    Mat_VarSetStructFieldByName(s, fields[i].first, i / names.size(), fields[i].second);
  }
  return s;
}

// Simulink's "Structure with time": x.time (N x 1), x.signals(k).values.
matvar_t* StructureWithTime(const char* name, const std::vector<std::vector<double>>& signals,
                            const std::vector<size_t>& widths) {
  std::vector<std::pair<const char*, matvar_t*>> sig;
  for (size_t k = 0; k < signals.size(); ++k) {
    sig.push_back({"values", Matrix("values", kN, widths[k], signals[k])});
  }
  matvar_t* s = Struct("signals", sig, signals.size());
  return Struct(name, {{"time", Matrix("time", kN, 1, Time())}, {"signals", s}});
}

class MatLogTest : public ::testing::TestWithParam<mat_ft> {
 protected:
  std::string Path(const std::string& name) { return dir_.File(name); }
  TempDir dir_;
};

void ExpectColumns(const Log& log) {
  ASSERT_EQ(log.size(), kN);
  EXPECT_EQ(log.input, InputKind::kTorque);
  EXPECT_TRUE(log.measured[0] && log.measured[1]);
  EXPECT_FALSE(log.measured[2]);
  for (size_t k = 0; k < kN; ++k) {
    EXPECT_DOUBLE_EQ(log.t[k], kT(k));
    EXPECT_DOUBLE_EQ(log.u[k](0), Tau(k, 0));
    EXPECT_DOUBLE_EQ(log.u[k](1), Tau(k, 1));
    EXPECT_DOUBLE_EQ(log.x[k](0), Alpha(k, 0));
    EXPECT_DOUBLE_EQ(log.x[k](1), Alpha(k, 1));
    EXPECT_EQ(log.x[k](2), 0.0);
  }
}

TEST_P(MatLogTest, MatrixColumnsByIndex) {
  const std::string p = Path("m.mat");
  {
    MatFile f(p, GetParam());
    f.Add(Matrix("simin", kN, 3, Columns({kT, kTm, kTt})));
    f.Add(Matrix("y", kN, 2, Columns({kAv, kAh})));
  }
  const Log log = ReadMatLog(
      p, ParseMatColumnMap("t=simin:1,tau_m=simin:2,tau_t=simin:3,alpha_v=y:1,alpha_h=y:2"));
  ExpectColumns(log);
  EXPECT_EQ(log.origin.format, "mat");
  EXPECT_EQ(log.origin.version, GetParam() == MAT_FT_MAT73 ? "7.3" : "5");
  ASSERT_EQ(log.origin.variables.size(), 5u);
  EXPECT_EQ(log.origin.variables[1].first, "tau_m");
  EXPECT_EQ(log.origin.variables[1].second, "simin:2");
}

TEST_P(MatLogTest, StructFieldsByNameWithoutMap) {
  const std::string p = Path("s.mat");
  {
    MatFile f(p, GetParam());
    f.Add(Struct("run", {{"time", Matrix("time", 1, kN, Time())},  // a row vector
                         {"tau_m", Matrix("tau_m", kN, 1, Columns({kTm}))},
                         {"tau_t", Matrix("tau_t", kN, 1, Columns({kTt}))},
                         {"alpha_v", Matrix("alpha_v", kN, 1, Columns({kAv}))},
                         {"alpha_h", Matrix("alpha_h", kN, 1, Columns({kAh}))},
                         {"note", Matrix("note", 1, 1, {1.0})}}));
  }
  const Log log = ReadMatLog(p, {});
  ExpectColumns(log);
  EXPECT_EQ(log.origin.variables[0], (std::pair<std::string, std::string>("t", "run.time")));
}

TEST_P(MatLogTest, TopLevelVariablesByNameWithoutMap) {
  const std::string p = Path("v.mat");
  {
    MatFile f(p, GetParam());
    f.Add(Matrix("t", kN, 1, Time()));
    f.Add(Matrix("tau_m", kN, 1, Columns({kTm})));
    f.Add(Matrix("tau_t", kN, 1, Columns({kTt})));
    f.Add(Matrix("alpha_v", kN, 1, Columns({kAv})));
    f.Add(Matrix("alpha_h", kN, 1, Columns({kAh})));
    f.Add(Matrix("other", 2, 2, {1, 2, 3, 4}));
  }
  ExpectColumns(ReadMatLog(p, {}));
}

TEST_P(MatLogTest, SimulinkStructureWithTime) {
  const std::string p = Path("sim.mat");
  {
    MatFile f(p, GetParam());
    // yout: one signal of width 2; uin: two signals of width 1 (a struct array).
    f.Add(StructureWithTime("yout", {Columns({kAv, kAh})}, {2}));
    f.Add(StructureWithTime("uin", {Columns({kTm}), Columns({kTt})}, {1, 1}));
  }
  ExpectColumns(ReadMatLog(
      p, ParseMatColumnMap("t=yout.time,alpha_v=yout:1,alpha_h=yout.signals.values:2,"
                           "tau_m=uin:1,tau_t=uin.signals(2).values")));
}

TEST_P(MatLogTest, WriteReadRoundTrip) {
  Log log;
  log.measured.fill(true);
  log.has_disturbance = true;
  for (size_t k = 0; k < kN; ++k) {
    log.t.push_back(kT(k));
    log.u.push_back(InputVector(Tau(k, 0), Tau(k, 1)));
    StateVector x;
    x << Alpha(k, 0), Alpha(k, 1), 0.3, -0.4, 120.0 + static_cast<double>(k), 140;
    log.x.push_back(x);
    log.d.push_back(DisturbanceVector(1e-3 * static_cast<double>(k), -1e-3));
  }
  const std::string p = Path("w.mat");
  WriteMatLog(p, log, GetParam() == MAT_FT_MAT73 ? MatVersion::kV73 : MatVersion::kV5);
  const Log back = ReadMatLog(p, {});
  EXPECT_EQ(back.origin.version, GetParam() == MAT_FT_MAT73 ? "7.3" : "5");
  ASSERT_EQ(back.size(), kN);
  EXPECT_TRUE(back.has_disturbance);
  for (size_t k = 0; k < kN; ++k) {
    EXPECT_EQ(back.t[k], log.t[k]);  // doubles stored as they are: bit for bit
    EXPECT_EQ(back.u[k], log.u[k]);
    EXPECT_EQ(back.x[k], log.x[k]);
    EXPECT_EQ(back.d[k], log.d[k]);
  }
  // No temporary file is left beside the output.
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir_.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
}

void ExpectError(const std::string& path, const std::string& map,
                 const std::vector<std::string>& parts) {
  try {
    ReadMatLog(path, map.empty() ? MatColumnMap() : ParseMatColumnMap(map));
    ADD_FAILURE() << "accepted with map " << map;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    for (const auto& part : parts) EXPECT_THAT(e.what(), HasSubstr(part)) << map;
  }
}

TEST_P(MatLogTest, ErrorsNameFileVariableAndColumn) {
  const std::string p = Path("bad.mat");
  std::vector<double> with_nan = Columns({kAv});
  with_nan[17] = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> back_in_time = Time();
  back_in_time[9] = back_in_time[8];
  {
    MatFile f(p, GetParam());
    f.Add(Matrix("simin", kN, 3, Columns({kT, kTm, kTt})));
    f.Add(Matrix("short", kN - 1, 1, std::vector<double>(kN - 1, 0.0)));
    f.Add(Matrix("nanny", kN, 1, with_nan));
    f.Add(Matrix("tback", kN, 1, back_in_time));
    f.Add(Struct("run", {{"alpha_v", Matrix("alpha_v", kN, 1, Columns({kAv}))}}));
  }
  const std::string base = "t=simin:1,tau_m=simin:2,tau_t=simin:3,";
  // (v7.3 files list their variables by name, v5 files in the order written.)
  ExpectError(p, base + "alpha_v=nope",
              {"variable 'nope'", "no variable 'nope'", "simin (50x3 double)", "run (1x1 struct)"});
  ExpectError(p, base + "alpha_v=simin:4",
              {"variable 'simin:4' (column 'alpha_v')", "column 4 out of range", "50x3"});
  ExpectError(p, base + "alpha_v=simin", {"column 'alpha_v'", "is 50x3: give a column"});
  ExpectError(p, base + "alpha_v=short", {"variable 'short' (column 'alpha_v') has 49 rows",
                                          "column 't' (simin:1) has 50"});
  ExpectError(p, base + "alpha_v=nanny", {"variable 'nanny' (column 'alpha_v'), row 18",
                                          "is not finite"});
  ExpectError(p, "t=tback,tau_m=simin:2,tau_t=simin:3,alpha_v=simin:1",
              {"variable 'tback' (column 't'), row 10", "time must increase strictly"});
  ExpectError(p, base + "alpha_v=run.alpha_h", {"no field 'alpha_h' (fields: alpha_v)"});
  ExpectError(p, base + "alpha_v=run(2).alpha_v", {"index 2 out of range"});
  ExpectError(p, base + "alpha_v=run", {"with fields alpha_v: name one"});
  ExpectError(p, base + "omega=simin:1", {"unknown column 'omega'"});
  ExpectError(p, "t=simin:1,alpha_v=simin:2", {"no input column"});
  // Without a mapping: the one struct's field alpha_v is found by name, the
  // rest is missing; the variables are listed.
  ExpectError(p, "", {"no input column", "columns found by name: alpha_v=run.alpha_v", "`map`",
                      "Variables in the file: ", "simin (50x3 double)", "short (49x1 double)"});
}

TEST_P(MatLogTest, NoNamesToGoByListsTheVariables) {
  const std::string p = Path("anon.mat");
  {
    MatFile f(p, GetParam());
    f.Add(Matrix("simin", kN, 3, Columns({kT, kTm, kTt})));
    f.Add(Matrix("tout", kN, 1, Time()));
  }
  ExpectError(p, "", {"no variables named like log columns", "`map`",
                      "Variables in the file: ", "simin (50x3 double)", "tout (50x1 double)"});
}

INSTANTIATE_TEST_SUITE_P(Versions, MatLogTest, ::testing::Values(MAT_FT_MAT5, MAT_FT_MAT73),
                         [](const auto& info) {
                           return std::string(info.param == MAT_FT_MAT73 ? "v73" : "v5");
                         });

TEST(MatLog, MapFromYamlFile) {
  TempDir dir;
  const MatColumnMap m = ParseMatColumnMap(dir.Write("map.yaml", "t: tout\nu_m: \"simin:2\"\n"));
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].first, "t");
  EXPECT_EQ(m[0].second.variable, "tout");
  EXPECT_EQ(m[1].second.variable, "simin");
  EXPECT_EQ(m[1].second.column, 2);
  try {
    ParseMatColumnMap(dir.Write("bad.yaml", "t: tout\nu_m: \"simin:0\"\n"));
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.yaml:2"));
    EXPECT_THAT(e.what(), HasSubstr("'0' is not a whole number >= 1"));
  }
}

TEST(MatLog, MapSyntaxErrors) {
  for (const auto& [spec, part] : std::vector<std::pair<std::string, std::string>>{
           {"t=tout,u_m", "`map` 'u_m': expected COLUMN=VARIABLE"},
           {"t=tout,t=x", "column 't' given twice"},
           {"t=tout:x", "'x' is not a whole number"},
           {"t=", "no variable"}}) {
    try {
      ParseMatColumnMap(spec);
      ADD_FAILURE() << spec;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(part)) << spec;
    }
  }
}

TEST(MatLog, NotAMatFile) {
  TempDir dir;
  const std::string p = dir.Write("x.mat", "t,tau_m,tau_t,alpha_v\n0,0,0,0\n");
  try {
    ReadMatLog(p, {});
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(p + ": not a MAT file"));
  }
  try {
    ReadAnyLog(dir.Write("x.csv", "t,tau_m,tau_t,alpha_v\n0,0,0,0\n1,0,0,0\n"),
               ParseMatColumnMap("t=t"));
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("`map` is for MAT files"));
  }
  EXPECT_TRUE(IsMatPath("a/B.MAT"));
  EXPECT_FALSE(IsMatPath("a.csv"));
}

}  // namespace
}  // namespace mat_log_test
}  // namespace trms
