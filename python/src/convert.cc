#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "bindings.h"
#include "trms/errors.h"

namespace trms::py_bind {

namespace {
PyObject* g_unknown_key = nullptr;

std::string ShapeOf(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    s += (i ? ", " : "") + std::to_string(a.shape(i));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

py::array_t<double> FloatArray(py::handle h, const std::string& what) {
  if (h.is_none()) ThrowValueError(what + ": expected an array of numbers, got None");
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(h);
  if (!a) {
    PyErr_Clear();
    ThrowValueError(what + ": expected an array of numbers, got " +
                    std::string(py::str(py::type::of(h).attr("__name__"))));
  }
  return a;
}

void CheckFinite(const double* v, size_t n, const std::string& what, long cols) {
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) {
      std::ostringstream ss;
      ss << what << ": entry ";
      if (cols > 0) {
        ss << "[" << i / static_cast<size_t>(cols) << ", " << i % static_cast<size_t>(cols) << "]";
      } else {
        ss << "[" << i << "]";
      }
      ss << " is " << v[i] << " (every value must be finite)";
      ThrowValueError(ss.str());
    }
  }
}
}  // namespace

void ThrowValueError(const std::string& message) { throw py::value_error(message); }

void RegisterUnknownKeyError(py::module_& m) {
  py::tuple bases = py::make_tuple(py::handle(PyExc_KeyError), py::handle(PyExc_ValueError));
  g_unknown_key = PyErr_NewException("trms.UnknownKeyError", bases.ptr(), nullptr);
  if (!g_unknown_key) throw py::error_already_set();
  m.attr("UnknownKeyError") = py::handle(g_unknown_key);
}

void ThrowUnknownKey(const std::string& message) {
  PyErr_SetString(g_unknown_key, message.c_str());
  throw py::error_already_set();
}

bool IsPath(py::handle h) {
  return py::isinstance<py::str>(h) || py::hasattr(h, "__fspath__");
}

std::string PathOf(py::handle h, const std::string& what) {
  if (py::isinstance<py::str>(h)) return h.cast<std::string>();
  if (py::hasattr(h, "__fspath__")) {
    py::object p = h.attr("__fspath__")();
    if (py::isinstance<py::str>(p)) return p.cast<std::string>();
  }
  ThrowValueError(what + ": expected a path (str or os.PathLike), got " +
                  std::string(py::str(py::type::of(h).attr("__name__"))));
}

double FiniteNumber(py::handle h, const std::string& what) {
  if (py::isinstance<py::bool_>(h) || !(py::isinstance<py::float_>(h) || py::isinstance<py::int_>(h) ||
                                        py::hasattr(h, "__float__"))) {
    ThrowValueError(what + ": expected a number, got " +
                    std::string(py::str(py::type::of(h).attr("__name__"))));
  }
  const double v = py::float_(py::reinterpret_borrow<py::object>(h)).cast<double>();
  if (!std::isfinite(v)) {
    std::ostringstream ss;
    ss << what << ": " << v << " is not a finite number";
    ThrowValueError(ss.str());
  }
  return v;
}

std::vector<double> FiniteVector(py::handle h, const std::string& what, long n) {
  py::array_t<double> a = FloatArray(h, what);
  if (a.ndim() != 1 || (n >= 0 && a.shape(0) != n) || a.shape(0) < 1) {
    ThrowValueError(what + ": expected shape (" + (n >= 0 ? std::to_string(n) : "N") +
                    ",), got " + ShapeOf(a));
  }
  std::vector<double> v(a.data(), a.data() + a.size());
  CheckFinite(v.data(), v.size(), what, 0);
  return v;
}

std::vector<double> FiniteMatrix(py::handle h, const std::string& what, long rows, long cols,
                                 long* rows_out) {
  py::array_t<double> a = FloatArray(h, what);
  if (a.ndim() != 2 || (rows >= 0 && a.shape(0) != rows) || a.shape(1) != cols) {
    ThrowValueError(what + ": expected shape (" + (rows >= 0 ? std::to_string(rows) : "N") +
                    ", " + std::to_string(cols) + "), got " + ShapeOf(a));
  }
  std::vector<double> v(a.data(), a.data() + a.size());
  CheckFinite(v.data(), v.size(), what, cols);
  if (rows_out) *rows_out = static_cast<long>(a.shape(0));
  return v;
}

StateVector StateOf(py::handle h, const std::string& what) {
  const std::vector<double> v = FiniteVector(h, what, kNx);
  StateVector x;
  for (int i = 0; i < kNx; ++i) x(i) = v[i];
  return x;
}

Eigen::Vector2d PairOf(py::handle h, const std::string& what) {
  const std::vector<double> v = FiniteVector(h, what, 2);
  return Eigen::Vector2d(v[0], v[1]);
}

py::array_t<double> ToArray(const double* data, size_t n) {
  py::array_t<double> a(static_cast<py::ssize_t>(n));
  std::copy(data, data + n, a.mutable_data());
  return a;
}

py::array_t<double> ToArray2(const std::vector<StateVector>& rows) {
  py::array_t<double> a({static_cast<py::ssize_t>(rows.size()), static_cast<py::ssize_t>(kNx)});
  double* out = a.mutable_data();
  for (size_t k = 0; k < rows.size(); ++k) {
    for (int i = 0; i < kNx; ++i) out[k * kNx + i] = rows[k](i);
  }
  return a;
}

Parameters ParamsOf(py::handle h, const std::string& what) {
  Parameters p;
  if (py::isinstance<Parameters>(h)) {
    p = h.cast<Parameters>();
  } else if (IsPath(h)) {
    p = LoadParameters(PathOf(h, what));
  } else {
    ThrowValueError(what + ": expected trms.Params or a parameter file path, got " +
                    std::string(py::str(py::type::of(h).attr("__name__"))));
  }
  const std::vector<std::string> problems = ValidateParameters(p);
  if (!problems.empty()) {
    std::string m = what + ": invalid parameters:";
    for (const std::string& s : problems) m += " " + s + ";";
    m.pop_back();
    ThrowValueError(m);
  }
  return p;
}

py::object JsonToPython(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(j.get<int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(j.get<uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(j.get<double>());
    case nlohmann::json::value_t::string: return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& e : j) l.append(JsonToPython(e));
      return std::move(l);
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = JsonToPython(it.value());
      return std::move(d);
    }
    default: return py::none();  // binary, discarded: never produced by the reports
  }
}

TempDir::TempDir() {
  std::string templ = (std::filesystem::temp_directory_path() / "trms-py-XXXXXX").string();
  if (!mkdtemp(templ.data())) throw std::runtime_error("cannot create a temporary folder " + templ);
  path_ = templ;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace trms::py_bind
