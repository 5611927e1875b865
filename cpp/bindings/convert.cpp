#include "convert.hpp"

#include <cmath>
#include <sstream>

namespace usrt::py_convert {

std::string shape_of(const py::array& a) {
  std::ostringstream s;
  s << "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s << (d ? ", " : "") << a.shape(d);
  if (a.ndim() == 1) s << ",";
  s << ")";
  return s.str();
}

namespace {
// a bool, a string or a complex number anywhere in a nested sequence (NumPy would make
// [True, 2.0] a float array and ["0"] numbers)
bool holds_non_real(const py::handle& obj, int depth = 0) {
  if (py::isinstance<py::bool_>(obj) || py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj) ||
      PyComplex_Check(obj.ptr()))
    return true;
  if (depth < 3 && (py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj)))
    for (const py::handle item : obj)
      if (holds_non_real(item, depth + 1)) return true;
  return false;
}
}  // namespace

void require_real(const py::handle& obj, const std::string& name) {
  bool bad = holds_non_real(obj);
  if (!bad && !py::isinstance<py::list>(obj) && !py::isinstance<py::tuple>(obj)) {
    // arrays and array-likes by their dtype: floats and integers only
    const py::array a = py::isinstance<py::array>(obj) ? py::reinterpret_borrow<py::array>(obj)
                                                       : py::array(py::module_::import("numpy").attr("asarray")(obj));
    const char kind = a.dtype().kind();
    bad = kind != 'f' && kind != 'i' && kind != 'u';
  }
  if (bad)
    throw py::value_error(name + ": expected real numbers, got " + py::repr(obj).cast<std::string>().substr(0, 80));
}

namespace {
CArray as_array(const py::handle& obj, const char* name) {
  require_real(obj, name);
  CArray a = CArray::ensure(obj);  // converts lists and other dtypes; null on failure
  if (!a) throw py::value_error(std::string(name) + ": expected an array of numbers");
  return a;
}

void check_finite(const CArray& a, const char* name) {
  const double* p = a.data();
  for (py::ssize_t i = 0; i < a.size(); ++i)
    if (!std::isfinite(p[i])) {
      std::ostringstream s;
      s << name << ": value at flat index " << i << " is not finite (" << p[i] << ")";
      throw py::value_error(s.str());
    }
}

[[noreturn]] void wrong_shape(const char* name, const std::string& expected, const py::array& a) {
  throw py::value_error(std::string(name) + ": expected shape " + expected + ", got " + shape_of(a));
}
}  // namespace

Eigen::VectorXd vector(const py::handle& obj, const char* name, Eigen::Index n) {
  const CArray a = as_array(obj, name);
  if (a.ndim() != 1 || a.shape(0) != n) wrong_shape(name, "(" + std::to_string(n) + ",)", a);
  check_finite(a, name);
  return Eigen::Map<const Eigen::VectorXd>(a.data(), n);
}

Eigen::MatrixXd matrix(const py::handle& obj, const char* name, Eigen::Index rows, Eigen::Index cols) {
  const CArray a = as_array(obj, name);
  if (a.ndim() != 2 || a.shape(0) != rows || a.shape(1) != cols)
    wrong_shape(name, "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")", a);
  check_finite(a, name);
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  return Eigen::Map<const RowMajor>(a.data(), rows, cols);
}

Eigen::MatrixXd stack(const py::handle& obj, const char* name, Eigen::Index rows, Eigen::Index cols) {
  const CArray a = as_array(obj, name);
  if (a.ndim() != 3 || a.shape(1) != rows || a.shape(2) != cols)
    wrong_shape(name, "(steps, " + std::to_string(rows) + ", " + std::to_string(cols) + ")", a);
  check_finite(a, name);
  const Eigen::Index steps = a.shape(0);
  Eigen::MatrixXd out(steps, rows * cols);
  const double* p = a.data();
  for (Eigen::Index s = 0; s < steps; ++s)
    for (Eigen::Index r = 0; r < rows; ++r)
      for (Eigen::Index c = 0; c < cols; ++c) out(s, c * rows + r) = p[(s * rows + r) * cols + c];
  return out;
}

py::array_t<double> to_numpy(const Eigen::VectorXd& v) {
  py::array_t<double> a(v.size());
  std::copy(v.data(), v.data() + v.size(), a.mutable_data());
  return a;
}

py::array_t<double> to_numpy(const Eigen::MatrixXd& m) {
  py::array_t<double> a({m.rows(), m.cols()});
  auto w = a.mutable_unchecked<2>();
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) w(r, c) = m(r, c);
  return a;
}

py::array_t<double> to_numpy_stack(const Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols) {
  py::array_t<double> a({m.rows(), rows, cols});
  auto w = a.mutable_unchecked<3>();
  for (Eigen::Index s = 0; s < m.rows(); ++s)
    for (Eigen::Index r = 0; r < rows; ++r)
      for (Eigen::Index c = 0; c < cols; ++c) w(s, r, c) = m(s, c * rows + r);
  return a;
}

void check_state(const py::tuple& state, std::size_t size, const char* type) {
  if (state.size() != size)
    throw py::value_error(std::string(type) + ": unpickled state has " + std::to_string(state.size()) +
                          " entries, expected " + std::to_string(size));
}

py::tuple taut_tuple(int mask) {
  py::list cables;
  for (int j = 0; j < 3; ++j)
    if (mask >> j & 1) cables.append(j + 1);
  return py::tuple(cables);
}

py::tuple taut_tuple(const std::vector<int>& masks) {
  py::list sets;
  for (int m : masks) sets.append(taut_tuple(m));
  return py::tuple(sets);
}

py::list taut_rows(const Eigen::MatrixXi& masks) {
  py::list rows;
  for (Eigen::Index s = 0; s < masks.rows(); ++s) {
    if (masks.row(s).minCoeff() < 0) {
      rows.append(py::none());
      continue;
    }
    py::list sets;
    for (Eigen::Index k = 0; k < masks.cols(); ++k) sets.append(taut_tuple(masks(s, k)));
    rows.append(py::tuple(sets));
  }
  return rows;
}

std::vector<int> taut_masks(const py::handle& sets, int n_segments, const char* name) {
  const std::string field(name);
  const std::string expected = "expected one tuple of taut cable numbers (1..3) per segment, e.g. ((2, 3), (1, 2))";
  if (!py::isinstance<py::sequence>(sets) || py::isinstance<py::str>(sets)) throw py::value_error(field + ": " + expected);
  const py::sequence seq = py::reinterpret_borrow<py::sequence>(sets);
  if (static_cast<int>(seq.size()) != n_segments)
    throw py::value_error(field + ": " + expected + "; got " + std::to_string(seq.size()) + " entries for " +
                          std::to_string(n_segments) + " segments");
  std::vector<int> masks;
  for (int k = 0; k < n_segments; ++k) {
    const std::string at = field + "[" + std::to_string(k) + "]";
    const py::handle entry = seq[k];
    if (!py::isinstance<py::sequence>(entry) || py::isinstance<py::str>(entry))
      throw py::value_error(at + ": expected a tuple of cable numbers (1..3), got " + py::repr(entry).cast<std::string>());
    int mask = 0;
    for (const py::handle c : py::reinterpret_borrow<py::sequence>(entry)) {
      const bool integer = py::isinstance<py::int_>(c) && !py::isinstance<py::bool_>(c);
      const int cable = integer ? c.cast<int>() : 0;
      if (cable < 1 || cable > 3)
        throw py::value_error(at + ": " + py::repr(c).cast<std::string>() + " is not a cable number (1, 2 or 3)");
      if (mask >> (cable - 1) & 1) throw py::value_error(at + ": cable " + std::to_string(cable) + " given twice");
      mask |= 1 << (cable - 1);
    }
    masks.push_back(mask);
  }
  return masks;
}

}  // namespace usrt::py_convert
