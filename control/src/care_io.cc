#include "trms/care_io.h"

#include <cmath>
#include <set>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "trms/errors.h"
#include "trms/io.h"

namespace trms {

namespace {

const char* const kKeys[] = {"A", "B", "Q", "R"};

// A JSON value -> a matrix: a non-empty list of non-empty, equal-length lists
// of finite numbers.
Eigen::MatrixXd ReadMatrix(const nlohmann::json& v, const std::string& source,
                           const std::string& key) {
  const std::string where = source + ": key '" + key + "'";
  if (!v.is_array() || v.empty()) {
    throw InputError(where + ": expected a non-empty list of rows (row-major nested lists), got " +
                     std::string(v.type_name()));
  }
  const size_t rows = v.size();
  size_t cols = 0;
  for (size_t i = 0; i < rows; ++i) {
    const nlohmann::json& row = v[i];
    if (!row.is_array() || row.empty()) {
      throw InputError(where + ": row " + std::to_string(i) +
                       " is not a non-empty list of numbers (got " + Printable(row.dump()) + ")");
    }
    if (i == 0) cols = row.size();
    if (row.size() != cols) {
      throw InputError(where + ": ragged matrix: row " + std::to_string(i) + " has " +
                       std::to_string(row.size()) + " entries, row 0 has " + std::to_string(cols));
    }
  }
  Eigen::MatrixXd m(rows, cols);
  for (size_t i = 0; i < rows; ++i) {
    for (size_t j = 0; j < cols; ++j) {
      const nlohmann::json& e = v[i][j];
      if (!e.is_number()) {
        throw InputError(where + ": entry [" + std::to_string(i) + "][" + std::to_string(j) +
                         "] = " + Printable(e.dump()) + " is not a number");
      }
      const double x = e.get<double>();
      if (!std::isfinite(x)) {
        throw InputError(where + ": entry [" + std::to_string(i) + "][" + std::to_string(j) +
                         "] is not finite");
      }
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = x;
    }
  }
  return m;
}

std::string Shape(const Eigen::MatrixXd& m) {
  return std::to_string(m.rows()) + "x" + std::to_string(m.cols());
}

std::string Number(double v) { return nlohmann::json(v).dump(); }  // NaN/Inf -> null

void WriteMatrix(std::ostringstream& out, const Eigen::MatrixXd& m) {
  if (m.size() == 0) {
    out << "[]";
    return;
  }
  out << "[\n";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    out << "    [";
    for (Eigen::Index j = 0; j < m.cols(); ++j) out << (j ? ", " : "") << Number(m(i, j));
    out << (i + 1 < m.rows() ? "],\n" : "]\n");
  }
  out << "  ]";
}

}  // namespace

CareProblem ParseCareProblem(const std::string& json_text, const std::string& source) {
  CheckNestingDepth(json_text, source, /*yaml=*/false);
  nlohmann::json doc;
  // A key given twice in one object is an error, not "the last one wins".
  std::vector<std::set<std::string>> keys;
  std::string duplicate;
  const nlohmann::json::parser_callback_t reject_duplicates =
      [&](int /*depth*/, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
        using E = nlohmann::json::parse_event_t;
        if (event == E::object_start) keys.emplace_back();
        if (event == E::object_end && !keys.empty()) keys.pop_back();
        if (event == E::key && !keys.empty() && duplicate.empty()) {
          const std::string k = parsed.get<std::string>();
          if (!keys.back().insert(k).second) duplicate = k;
        }
        return true;
      };
  try {
    doc = nlohmann::json::parse(json_text, reject_duplicates);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(source + ": invalid JSON: " + Printable(e.what(), 200));
  } catch (const nlohmann::json::exception& e) {
    // e.g. out_of_range.406: a number literal beyond double's range (found
    // by fuzz_care_json: "9999e681").
    throw InputError(source + ": invalid JSON: " + e.what());
  }
  if (!duplicate.empty()) {
    throw InputError(source + ": key '" + Printable(duplicate) + "' appears twice in one object");
  }
  if (!doc.is_object()) {
    throw InputError(source + ": expected a JSON object with keys A, B, Q, R, got " +
                     std::string(doc.type_name()));
  }
  for (const auto& item : doc.items()) {
    bool known = false;
    for (const char* k : kKeys) known = known || item.key() == k;
    if (!known) {
      throw InputError(source + ": unknown key '" + Printable(item.key()) +
                       "' (accepted: A, B, Q, R)");
    }
  }
  for (const char* k : kKeys) {
    if (!doc.contains(k)) throw InputError(source + ": missing key '" + std::string(k) + "'");
  }
  CareProblem p;
  p.A = ReadMatrix(doc["A"], source, "A");
  p.B = ReadMatrix(doc["B"], source, "B");
  p.Q = ReadMatrix(doc["Q"], source, "Q");
  p.R = ReadMatrix(doc["R"], source, "R");
  const auto n = p.A.rows(), m = p.B.cols();
  if (p.A.cols() != n) {
    throw InputError(source + ": key 'A': is " + Shape(p.A) + ", must be square (n x n)");
  }
  if (p.B.rows() != n) {
    throw InputError(source + ": key 'B': is " + Shape(p.B) + ", must have n = " +
                     std::to_string(n) + " rows like A");
  }
  if (p.Q.rows() != n || p.Q.cols() != n) {
    throw InputError(source + ": key 'Q': is " + Shape(p.Q) + ", must be " + std::to_string(n) +
                     "x" + std::to_string(n) + " like A");
  }
  if (p.R.rows() != m || p.R.cols() != m) {
    throw InputError(source + ": key 'R': is " + Shape(p.R) + ", must be " + std::to_string(m) +
                     "x" + std::to_string(m) + " (m = columns of B)");
  }
  return p;
}

CareProblem LoadCareProblem(const std::string& path) {
  return ParseCareProblem(ReadFile(path), path);
}

std::string CareResultToJson(const CareResult& r) {
  std::ostringstream out;
  out << "{\n  \"X\": ";
  WriteMatrix(out, r.X);
  out << ",\n  \"K\": ";
  WriteMatrix(out, r.K);
  out << ",\n  \"residual\": " << Number(r.residual);
  out << ",\n  \"status\": " << nlohmann::json(CareStatusName(r.status)).dump();
  out << ",\n  \"message\": " << nlohmann::json(r.message).dump();
  out << ",\n  \"closed_loop_eigenvalues\": [";
  for (Eigen::Index i = 0; i < r.closed_loop_eigenvalues.size(); ++i) {
    out << (i ? ", " : "") << "[" << Number(r.closed_loop_eigenvalues(i).real()) << ", "
        << Number(r.closed_loop_eigenvalues(i).imag()) << "]";
  }
  out << "]\n}\n";
  return out.str();
}

}  // namespace trms
