// MAT-file logs through libmatio (trms/mat_log.h).
#include "trms/mat_log.h"

#include <matio.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <mutex>

#include "log_columns.h"
#include "trms/errors.h"
#include "trms/io.h"
#include "trms/yaml_util.h"

namespace trms {

namespace {

using namespace log_internal;

// matio reports through a global log function (by default to stderr): kept
// quiet here, its last message goes into our error.
thread_local std::string g_matio_message;
void QuietLog(int /*level*/, char* message) { g_matio_message = message ? message : ""; }
void InitMatio() {
  static std::once_flag once;
  std::call_once(once, [] { Mat_LogInitFunc("trms", QuietLog); });
}
std::string MatioSays() {
  return g_matio_message.empty() ? "" : " (matio: " + Printable(g_matio_message) + ")";
}

struct CloseMat { void operator()(mat_t* m) const { Mat_Close(m); } };
struct FreeVar { void operator()(matvar_t* v) const { Mat_VarFree(v); } };
using MatFile = std::unique_ptr<mat_t, CloseMat>;
using MatVar = std::unique_ptr<matvar_t, FreeVar>;

const char* ClassName(matio_classes c) {
  switch (c) {
    case MAT_C_EMPTY: return "empty";
    case MAT_C_CELL: return "cell";
    case MAT_C_STRUCT: return "struct";
    case MAT_C_OBJECT: return "object";
    case MAT_C_CHAR: return "char";
    case MAT_C_SPARSE: return "sparse";
    case MAT_C_DOUBLE: return "double";
    case MAT_C_SINGLE: return "single";
    case MAT_C_INT8: return "int8";
    case MAT_C_UINT8: return "uint8";
    case MAT_C_INT16: return "int16";
    case MAT_C_UINT16: return "uint16";
    case MAT_C_INT32: return "int32";
    case MAT_C_UINT32: return "uint32";
    case MAT_C_INT64: return "int64";
    case MAT_C_UINT64: return "uint64";
    default: return "unsupported";
  }
}

size_t NumElements(const matvar_t* v) {
  size_t n = 1;
  for (int i = 0; i < v->rank; ++i) n *= v->dims[i];
  return n;
}

std::string SizeText(const matvar_t* v) {
  std::string s;
  for (int i = 0; i < v->rank; ++i) s += (i ? "x" : "") + std::to_string(v->dims[i]);
  return s.empty() ? "0x0" : s;
}

std::string Describe(const matvar_t* v) {
  return SizeText(v) + " " + (v->isLogical ? "logical" : ClassName(v->class_type));
}

std::string FieldNames(matvar_t* v) {
  std::string s;
  const unsigned n = Mat_VarGetNumberOfFields(v);
  char* const* names = Mat_VarGetStructFieldnames(v);
  for (unsigned i = 0; i < n && names; ++i) s += (i ? ", " : "") + std::string(names[i]);
  return s.empty() ? "none" : s;
}

// "tout (1001x1 double), yout (1x1 struct), ..." of the whole file.
std::string ListVariables(mat_t* mat) {
  Mat_Rewind(mat);
  std::string s;
  int n = 0;
  for (;;) {
    MatVar v(Mat_VarReadNextInfo(mat));
    if (!v) break;
    if (++n > 40) {
      s += ", ...";
      break;
    }
    s += (s.empty() ? "" : ", ") + std::string(v->name ? v->name : "?") + " (" + Describe(v.get()) +
         ")";
  }
  return s.empty() ? "none" : s;
}

// A numeric variable as an N x m column-major matrix of doubles (a 1 x N row
// vector as N x 1).
struct Matrix {
  size_t rows = 0, cols = 0;
  std::vector<double> data;  // column-major
  std::string size_text;
};

template <typename T>
bool CopyAs(const matvar_t* v, size_t n, std::vector<double>* out) {
  if (v->data_size != sizeof(T) || v->data == nullptr || v->nbytes < n * sizeof(T)) return false;
  const T* p = static_cast<const T*>(v->data);
  for (size_t i = 0; i < n; ++i) (*out)[i] = static_cast<double>(p[i]);
  return true;
}

bool ToDoubles(const matvar_t* v, size_t n, std::vector<double>* out) {
  out->assign(n, 0.0);
  if (n == 0) return true;
  switch (v->class_type) {
    case MAT_C_DOUBLE: return CopyAs<double>(v, n, out);
    case MAT_C_SINGLE: return CopyAs<float>(v, n, out);
    case MAT_C_INT8: return CopyAs<int8_t>(v, n, out);
    case MAT_C_UINT8: return CopyAs<uint8_t>(v, n, out);
    case MAT_C_INT16: return CopyAs<int16_t>(v, n, out);
    case MAT_C_UINT16: return CopyAs<uint16_t>(v, n, out);
    case MAT_C_INT32: return CopyAs<int32_t>(v, n, out);
    case MAT_C_UINT32: return CopyAs<uint32_t>(v, n, out);
    case MAT_C_INT64: return CopyAs<int64_t>(v, n, out);
    case MAT_C_UINT64: return CopyAs<uint64_t>(v, n, out);
    default: return false;
  }
}

bool IsNumeric(const matvar_t* v) {
  return v->class_type >= MAT_C_DOUBLE && v->class_type <= MAT_C_UINT64;
}

// `where` prefixes the messages: "run.mat: variable 'simin'".
Matrix NumericMatrix(const matvar_t* v, const std::string& where) {
  if (!IsNumeric(v)) {
    throw InputError(where + " is a " + Describe(v) + ", not a numeric matrix");
  }
  if (v->isComplex) throw InputError(where + " is complex (" + SizeText(v) + "): expected real");
  if (v->rank != 2) throw InputError(where + " has rank " + std::to_string(v->rank) + " (" +
                                     SizeText(v) + "): expected a matrix or a vector");
  Matrix m;
  m.size_text = SizeText(v);
  m.rows = v->dims[0];
  m.cols = v->dims[1];
  if (m.rows == 1 && m.cols > 1) std::swap(m.rows, m.cols);  // a row vector
  if (!ToDoubles(v, m.rows * m.cols, &m.data)) {
    throw InputError(where + " (" + Describe(v) + "): its data could not be read" + MatioSays());
  }
  return m;
}

// Columns of b appended to a (same rows).
void AppendColumns(Matrix* a, const Matrix& b, const std::string& where) {
  if (a->cols == 0) {
    *a = b;
    return;
  }
  if (b.rows != a->rows) {
    throw InputError(where + ": its signals have different lengths (" + std::to_string(a->rows) +
                     " and " + std::to_string(b.rows) + " rows)");
  }
  a->data.insert(a->data.end(), b.data.begin(), b.data.end());
  a->cols += b.cols;
  a->size_text = std::to_string(a->rows) + "x" + std::to_string(a->cols);
}

struct Segment {
  std::string name;
  size_t index = 0;  // 1-based; 0: none given
};

std::vector<Segment> ParsePath(const std::string& path, const std::string& where) {
  std::vector<Segment> out;
  size_t pos = 0;
  while (true) {
    const size_t dot = path.find('.', pos);
    std::string s = path.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos);
    Segment seg;
    const size_t open = s.find('(');
    if (open != std::string::npos) {
      const std::string idx = s.substr(open + 1, s.size() >= open + 2 ? s.size() - open - 2 : 0);
      char* end = nullptr;
      const long k = std::strtol(idx.c_str(), &end, 10);
      if (s.back() != ')' || idx.empty() || *end != '\0' || k < 1) {
        throw InputError(where + ": '" + Printable(s) + "': expected NAME(INDEX) with INDEX >= 1");
      }
      seg.index = static_cast<size_t>(k);
      s = s.substr(0, open);
    }
    const bool ok = !s.empty() && (std::isalpha(static_cast<unsigned char>(s[0])) != 0) &&
                    std::all_of(s.begin(), s.end(), [](char c) {
                      return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_';
                    });
    if (!ok) throw InputError(where + ": '" + Printable(s) + "' is not a MATLAB name");
    seg.name = s;
    out.push_back(seg);
    if (dot == std::string::npos) break;
    pos = dot + 1;
  }
  return out;
}

class MatReader {
 public:
  explicit MatReader(const std::string& path) : path_(path) {
    InitMatio();
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::exists(path, ec)) throw InputError(path + ": cannot open: no such file");
    if (!fs::is_regular_file(path, ec)) throw InputError(path + ": not a regular file");
    if (fs::file_size(path, ec) > kMaxInputFileBytes) {
      throw InputError(path + ": larger than the limit of " +
                       std::to_string(kMaxInputFileBytes >> 20) + " MiB for an input file");
    }
    g_matio_message.clear();
    mat_.reset(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
    if (!mat_) throw InputError(path + ": not a MAT file (v4, v5 or v7.3), or unreadable" +
                                MatioSays());
    switch (Mat_GetVersion(mat_.get())) {
      case MAT_FT_MAT73: version_ = "7.3"; break;
      case MAT_FT_MAT5: version_ = "5"; break;
      case MAT_FT_MAT4: version_ = "4"; break;
      default: version_ = "unknown"; break;
    }
  }
  const std::string& version() const { return version_; }
  std::string Variables() { return ListVariables(mat_.get()); }

  // The top-level variables' names and classes.
  std::vector<std::pair<std::string, matio_classes>> Infos() {
    Mat_Rewind(mat_.get());
    std::vector<std::pair<std::string, matio_classes>> out;
    for (;;) {
      MatVar v(Mat_VarReadNextInfo(mat_.get()));
      if (!v) break;
      if (v->name) out.emplace_back(v->name, v->class_type);
    }
    return out;
  }

  // The matrix a variable path names (see the header).
  Matrix Resolve(const std::string& path) {
    const std::string where = path_ + ": variable '" + Printable(path) + "'";
    const std::vector<Segment> segs = ParsePath(path, where);
    matvar_t* node = Top(segs[0].name, where);
    for (size_t i = 0; i < segs.size(); ++i) {
      const Segment& s = segs[i];
      if (i > 0) node = Field(node, ElementOf(node, segs[i - 1], where), s.name, where);
      if (s.index > 0 && node->class_type != MAT_C_STRUCT) {
        throw InputError(where + ": '" + s.name + "(" + std::to_string(s.index) +
                         ")': (INDEX) selects an element of a struct array, '" + s.name +
                         "' is a " + Describe(node) + " (a column is VARIABLE:COLUMN)");
      }
      if (s.index > NumElements(node)) {
        throw InputError(where + ": index " + std::to_string(s.index) + " out of range: '" +
                         s.name + "' is a " + Describe(node));
      }
    }
    if (node->class_type != MAT_C_STRUCT) return NumericMatrix(node, where);
    return StructMatrix(node, segs.back().index, where);
  }

 private:
  matvar_t* Top(const std::string& name, const std::string& where) {
    for (auto& v : read_) {
      if (name == v->name) return v.get();
    }
    g_matio_message.clear();
    MatVar v(Mat_VarRead(mat_.get(), name.c_str()));
    if (!v) {
      throw InputError(where + ": no variable '" + name + "' in the file" + MatioSays() +
                       " (variables: " + Variables() + ")");
    }
    read_.push_back(std::move(v));
    return read_.back().get();
  }

  // The struct element a segment selects (0-based).
  static size_t ElementOf(matvar_t* node, const Segment& s, const std::string& where) {
    if (node->class_type != MAT_C_STRUCT) {
      throw InputError(where + ": '" + s.name + "' is a " + Describe(node) +
                       ", not a struct: it has no fields");
    }
    if (s.index == 0 && NumElements(node) != 1) {
      throw InputError(where + ": '" + s.name + "' is a " + Describe(node) +
                       " array: give an element, e.g. " + s.name + "(1)");
    }
    return s.index == 0 ? 0 : s.index - 1;
  }

  static matvar_t* Field(matvar_t* node, size_t element, const std::string& name,
                         const std::string& where) {
    matvar_t* f = Mat_VarGetStructFieldByName(node, name.c_str(), element);
    if (!f) {
      throw InputError(where + ": no field '" + name + "' (fields: " + FieldNames(node) + ")");
    }
    return f;
  }

  // A struct as a matrix: a Simulink "Structure with time" (its `signals`),
  // or a signals array (each element's `values`, side by side).
  static Matrix StructMatrix(matvar_t* node, size_t index, const std::string& where) {
    const size_t n = NumElements(node);
    if (n == 0) throw InputError(where + " is an empty struct array");
    const size_t element = index == 0 ? 0 : index - 1;
    if (matvar_t* signals = Mat_VarGetStructFieldByName(node, "signals", element)) {
      if (signals->class_type != MAT_C_STRUCT) {
        throw InputError(where + ": its field 'signals' is a " + Describe(signals) +
                         ", not a struct");
      }
      return StructMatrix(signals, 0, where + ".signals");
    }
    if (Mat_VarGetStructFieldByName(node, "values", element)) {
      Matrix m;
      const size_t from = index == 0 ? 0 : element, to = index == 0 ? n : element + 1;
      for (size_t k = from; k < to; ++k) {
        const std::string w = where + (n > 1 ? "(" + std::to_string(k + 1) + ")" : "") + ".values";
        matvar_t* values = Mat_VarGetStructFieldByName(node, "values", k);
        if (!values) throw InputError(w + ": missing");
        AppendColumns(&m, NumericMatrix(values, w), where);
      }
      return m;
    }
    throw InputError(where + " is a " + Describe(node) + " with fields " + FieldNames(node) +
                     ": name one (VARIABLE.FIELD), or give a Simulink \"Structure with time\" "
                     "(fields time, signals)");
  }

  std::string path_, version_;
  MatFile mat_;
  std::vector<MatVar> read_;  // top-level variables read so far
};

// The mapping when none is given (see the header).
MatColumnMap DefaultMap(MatReader& reader, const std::string& path) {
  MatColumnMap map;
  const auto infos = reader.Infos();
  // In log-column order (t, inputs, states, disturbances), whatever the file's.
  for (int r = 0; r < kNumRoles; ++r) {
    for (const auto& [name, cls] : infos) {
      if (name == RoleName(r)) map.push_back({name, {name, 0}});
    }
  }
  if (!map.empty()) return map;
  std::vector<std::string> structs;
  for (const auto& [name, cls] : infos) {
    if (cls == MAT_C_STRUCT) structs.push_back(name);
  }
  if (structs.size() == 1) {
    // Fields named like log columns; `time` for t when there is no `t`.
    const std::string& s = structs[0];
    for (int r = 0; r < kNumRoles; ++r) {
      try {
        reader.Resolve(s + "." + RoleName(r));
        map.push_back({RoleName(r), {s + "." + RoleName(r), 0}});
      } catch (const InputError&) {
        if (r == kT) {
          try {
            reader.Resolve(s + ".time");
            map.push_back({"t", {s + ".time", 0}});
          } catch (const InputError&) {
          }
        }
      }
    }
    if (!map.empty()) return map;
  }
  throw InputError(path + ": no variables named like log columns (t, tau_m,tau_t or u_m,u_t, "
                   "alpha_v, ...; known: " + KnownColumns() + "), and no single struct with such "
                   "fields: give the columns' variables (`map`: t=VARIABLE,u_m=VARIABLE:COLUMN,"
                   "...). Variables in the file: " + reader.Variables());
}

MatColumnSource ParseSource(const std::string& text, const std::string& where) {
  MatColumnSource s;
  const size_t colon = text.rfind(':');
  s.variable = text.substr(0, colon);
  if (colon != std::string::npos) {
    const std::string idx = text.substr(colon + 1);
    char* end = nullptr;
    const long k = std::strtol(idx.c_str(), &end, 10);
    if (idx.empty() || *end != '\0' || k < 1 || k > 1000000) {
      throw InputError(where + ": column index '" + Printable(idx) +
                       "' is not a whole number >= 1 (1-based)");
    }
    s.column = static_cast<int>(k);
  }
  if (s.variable.empty()) throw InputError(where + ": no variable");
  return s;
}

std::string Trimmed(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

}  // namespace

bool IsMatPath(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".mat";
}

MatColumnMap ParseMatColumnMap(const std::string& spec) {
  MatColumnMap map;
  auto add = [&](const std::string& column, const std::string& source, const std::string& where) {
    for (const auto& [c, s] : map) {
      if (c == column) throw InputError(where + ": column '" + Printable(column) + "' given twice");
    }
    map.push_back({column, ParseSource(source, where)});
  };
  if (spec.find('=') == std::string::npos) {
    const YAML::Node root = LoadYamlFile(spec);
    if (!root.IsMap()) {
      throw InputError(YamlWhere(spec, root) + ": `map`: expected a mapping COLUMN: VARIABLE[:INDEX]");
    }
    for (const auto& kv : root) {
      const std::string where = YamlWhere(spec, kv.first) + ": `map`";
      if (!kv.first.IsScalar() || !kv.second.IsScalar()) {
        throw InputError(where + ": expected COLUMN: VARIABLE[:INDEX]");
      }
      add(kv.first.as<std::string>(), kv.second.as<std::string>(),
          where + " '" + Printable(kv.first.as<std::string>()) + "'");
    }
    return map;
  }
  size_t pos = 0;
  while (pos <= spec.size()) {
    const size_t comma = spec.find(',', pos);
    const std::string item =
        Trimmed(spec.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos));
    const std::string where = "`map` '" + Printable(item) + "'";
    const size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw InputError(where + ": expected COLUMN=VARIABLE[:INDEX]");
    add(Trimmed(item.substr(0, eq)), Trimmed(item.substr(eq + 1)), where);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return map;
}

Log ReadMatLog(const std::string& path, const MatColumnMap& given, const LogReadOptions& options) {
  MatReader reader(path);
  const MatColumnMap map = given.empty() ? DefaultMap(reader, path) : given;
  std::vector<std::string> names;
  for (const auto& [column, source] : map) names.push_back(column);
  Log log;
  log.source = path;
  log.origin.format = "mat";
  log.origin.version = reader.version();
  std::vector<int> roles;
  try {
    roles = CheckColumns(names, path, options, &log);
  } catch (const InputError& e) {
    if (!given.empty()) throw;
    // The columns were found by name: say which, and what else there is.
    std::string found;
    for (const auto& [column, source] : map) {
      found += (found.empty() ? "" : ", ") + column + "=" + source.variable;
    }
    throw InputError(std::string(e.what()) + " (columns found by name: " + found +
                     "; give the columns' variables with `map`). Variables in the file: " +
                     reader.Variables());
  }
  // Each column's values, checked.
  std::vector<std::vector<double>> columns;
  for (size_t c = 0; c < map.size(); ++c) {
    const auto& [name, src] = map[c];
    const std::string label =
        src.variable + (src.column > 0 ? ":" + std::to_string(src.column) : "");
    const std::string where = path + ": variable '" + Printable(label) + "' (column '" + name + "')";
    const Matrix m = reader.Resolve(src.variable);
    if (src.column == 0 && m.cols != 1) {
      throw InputError(where + " is " + m.size_text + ": give a column, e.g. " + name + "=" +
                       src.variable + ":1");
    }
    if (src.column > 0 && static_cast<size_t>(src.column) > m.cols) {
      throw InputError(where + ": column " + std::to_string(src.column) + " out of range: '" +
                       src.variable + "' is " + m.size_text + " (" + std::to_string(m.cols) +
                       " column" + (m.cols == 1 ? "" : "s") + ")");
    }
    const size_t col = src.column > 0 ? static_cast<size_t>(src.column - 1) : 0;
    std::vector<double> v(m.data.begin() + static_cast<std::ptrdiff_t>(col * m.rows),
                          m.data.begin() + static_cast<std::ptrdiff_t>((col + 1) * m.rows));
    for (size_t k = 0; k < v.size(); ++k) {
      const std::string problem = ValueProblem(v[k]);
      if (!problem.empty()) {
        throw InputError(where + ", row " + std::to_string(k + 1) + ": value " +
                         FormatDouble(v[k]) + " " + problem);
      }
    }
    if (!columns.empty() && v.size() != columns[0].size()) {
      throw InputError(where + " has " + std::to_string(v.size()) + " rows, column '" + names[0] +
                       "' (" + log.origin.variables[0].second + ") has " +
                       std::to_string(columns[0].size()) + ": the columns must be equally long");
    }
    log.origin.variables.push_back({name, label});
    columns.push_back(std::move(v));
  }
  const size_t n = columns[0].size();
  for (size_t k = 0; k < n; ++k) {
    Row row;
    for (size_t c = 0; c < columns.size(); ++c) row.Set(roles[c], columns[c][k]);
    if (!log.t.empty() && !(row.t > log.t.back())) {
      size_t tc = 0;
      while (roles[tc] != kT) ++tc;
      throw InputError(path + ": variable '" + log.origin.variables[tc].second +
                       "' (column 't'), row " + std::to_string(k + 1) + ": time " +
                       FormatDouble(row.t) + " s is not after the previous row's " +
                       FormatDouble(log.t.back()) + " s (time must increase strictly)");
    }
    log.t.push_back(row.t);
    log.u.push_back(row.u);
    log.x.push_back(row.x);
    if (log.has_disturbance) log.d.push_back(row.d);
  }
  if (log.size() < options.min_rows) {
    throw InputError(path + ": " + std::to_string(log.size()) + " rows; at least " +
                     std::to_string(options.min_rows) + " needed");
  }
  return log;
}

Log ReadAnyLog(const std::string& path, const MatColumnMap& map, const LogReadOptions& options) {
  if (IsMatPath(path)) return ReadMatLog(path, map, options);
  if (!map.empty()) {
    throw InputError(path + ": `map` is for MAT files (.mat); a CSV log names its columns in "
                     "its header");
  }
  return ReadLog(path, options);
}

const char* MatVersionName(MatVersion v) { return v == MatVersion::kV73 ? "7.3" : "5"; }

MatVersion ParseMatVersion(const std::string& text, const std::string& field) {
  if (text == "5") return MatVersion::kV5;
  if (text == "7.3") return MatVersion::kV73;
  throw InputError("`" + field + "`: '" + Printable(text) + "' (expected 5 or 7.3)");
}

void WriteMatLog(const std::string& path, const Log& log, MatVersion version) {
  InitMatio();
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  // matio writes a file by name: into a private temporary file first, whose
  // bytes then replace `path` atomically.
  std::string tmp = (dir / ("." + target.filename().string() + ".matXXXXXX")).string();
  const int fd = mkstemp(tmp.data());
  if (fd < 0) throw InputError(path + ": cannot write (folder '" + dir.string() + "')");
  ::close(fd);
  struct Unlink {
    std::string p;
    ~Unlink() { ::unlink(p.c_str()); }
  } cleanup{tmp};
  g_matio_message.clear();
  MatFile mat(Mat_CreateVer(tmp.c_str(), "trms log (t [s], inputs, states in SI units)",
                            version == MatVersion::kV73 ? MAT_FT_MAT73 : MAT_FT_MAT5));
  if (!mat) throw InputError(path + ": cannot create a MAT file" + MatioSays());
  const size_t n = log.size();
  auto write = [&](const char* name, const std::vector<double>& values) {
    size_t dims[2] = {n, 1};
    std::vector<double> data = values;
    MatVar v(Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data.data(),
                           MAT_F_DONT_COPY_DATA));
    if (!v || Mat_VarWrite(mat.get(), v.get(), MAT_COMPRESSION_NONE) != 0) {
      throw InputError(path + ": writing variable '" + name + "' failed" + MatioSays());
    }
  };
  write("t", log.t);
  std::vector<double> col(n);
  for (int j = 0; j < kNu; ++j) {
    for (size_t k = 0; k < n; ++k) col[k] = log.u[k](j);
    write(InputName(log.input, j), col);
  }
  for (int i = 0; i < kNx; ++i) {
    if (!log.measured[i]) continue;
    for (size_t k = 0; k < n; ++k) col[k] = log.x[k](i);
    write(StateName(i), col);
  }
  if (log.has_disturbance) {
    for (int j = 0; j < kNd; ++j) {
      for (size_t k = 0; k < n; ++k) col[k] = log.d[k](j);
      write(DisturbanceName(j), col);
    }
  }
  mat.reset();  // Mat_Close flushes
  WriteFileAtomically(path, ReadFile(tmp));
}

void WriteAnyLog(const std::string& path, const Log& log, MatVersion version) {
  if (IsMatPath(path)) {
    WriteMatLog(path, log, version);
  } else {
    WriteLog(path, log);
  }
}

}  // namespace trms
