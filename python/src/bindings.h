// Shared helpers of the Python module trms (python/src/*.cc): argument
// conversion with ValueError for bad input, and nlohmann::json -> Python.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "trms/model.h"
#include "trms/parameters.h"

namespace trms::py_bind {

namespace py = pybind11;

// Raises ValueError(message) (as a C++ exception pybind11 translates).
[[noreturn]] void ThrowValueError(const std::string& message);

// The exception raised for an unknown parameter name: trms.UnknownKeyError,
// both a KeyError (dict-like lookups) and a ValueError (bad input).
[[noreturn]] void ThrowUnknownKey(const std::string& message);
void RegisterUnknownKeyError(py::module_& m);

// A str or os.PathLike -> path; else ValueError naming `what`.
std::string PathOf(py::handle h, const std::string& what);
bool IsPath(py::handle h);

// A finite number; else ValueError naming `what`.
double FiniteNumber(py::handle h, const std::string& what);

// A 1-D float array of `n` finite numbers (n < 0: any length >= 1); else
// ValueError naming `what` and the shape it got.
std::vector<double> FiniteVector(py::handle h, const std::string& what, long n);
// A 2-D float array of shape (rows, cols) (rows < 0: any) of finite numbers,
// row-major.
std::vector<double> FiniteMatrix(py::handle h, const std::string& what, long rows, long cols,
                                 long* rows_out);

StateVector StateOf(py::handle h, const std::string& what);
Eigen::Vector2d PairOf(py::handle h, const std::string& what);

py::array_t<double> ToArray(const double* data, size_t n);
py::array_t<double> ToArray2(const std::vector<StateVector>& rows);

// A Params object or a parameter file path -> Parameters (checked by
// ValidateParameters: ValueError listing the problems).
Parameters ParamsOf(py::handle h, const std::string& what);

// JSON -> dict / list / float / int / str / bool / None.
py::object JsonToPython(const nlohmann::json& j);

// A temporary folder, removed (recursively) when it goes out of scope.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

void BindModel(py::module_& m);
void BindControl(py::module_& m);
void BindStages(py::module_& m);

}  // namespace trms::py_bind
