#include "convert.hpp"

#include <cmath>
#include <map>
#include <memory>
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

Eigen::MatrixXd steps(const py::handle& obj, const char* name, const std::vector<Eigen::Index>& shape) {
  const CArray a = as_array(obj, name);
  std::string expected = "(steps";
  Eigen::Index width = 1;
  for (Eigen::Index d : shape) {
    expected += ", " + std::to_string(d);
    width *= d;
  }
  expected += ")";
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size()) + 1;
  for (std::size_t d = 0; ok && d < shape.size(); ++d) ok = a.shape(d + 1) == shape[d];
  if (!ok) wrong_shape(name, expected, a);
  check_finite(a, name);
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  return Eigen::Map<const RowMajor>(a.data(), a.shape(0), width);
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

namespace {
// The buffer of `m` moved into a capsule and viewed as a C-order array of `shape`: element i
// of the buffer (column-major) goes to flat index to(i), by following the permutation's
// cycles in place (one bit per element marks those placed).
template <class Matrix, class Destination>
py::array_t<double> take(Matrix&& m, const std::vector<py::ssize_t>& shape, Destination to) {
  if (m.size() == 0) return py::array_t<double>(shape);
  auto owned = std::make_unique<Matrix>(std::move(m));
  double* a = owned->data();
  const Eigen::Index n = owned->size();
  std::vector<bool> placed(static_cast<std::size_t>(n));
  for (Eigen::Index start = 0; start < n; ++start) {
    if (placed[start]) continue;
    double carried = a[start];
    Eigen::Index from = start;
    do {
      const Eigen::Index dest = to(from);
      std::swap(carried, a[dest]);
      placed[dest] = true;
      from = dest;
    } while (from != start);
  }
  py::capsule owner(owned.get(), [](void* p) { delete static_cast<Matrix*>(p); });
  owned.release();
  return py::array_t<double>(shape, a, owner);
}
}  // namespace

py::array_t<double> take_numpy(Eigen::MatrixXd&& m) {
  const Eigen::Index rows = m.rows(), cols = m.cols();
  return take(std::move(m), {rows, cols}, [rows, cols](Eigen::Index i) { return (i % rows) * cols + i / rows; });
}

py::array_t<double> take_numpy(Eigen::VectorXd&& v) {
  const Eigen::Index n = v.size();
  return take(std::move(v), {n}, [](Eigen::Index i) { return i; });
}

py::array_t<double> take_numpy_stack(Eigen::MatrixXd&& m, Eigen::Index rows, Eigen::Index cols) {
  const Eigen::Index steps = m.rows();
  // column c rows + r of step s is element (s, r, c)
  return take(std::move(m), {steps, rows, cols}, [steps, rows, cols](Eigen::Index i) {
    const Eigen::Index s = i % steps, column = i / steps;
    return (s * rows + column % rows) * cols + column / rows;
  });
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
  py::list rows(masks.rows());
  std::map<std::vector<int>, py::object> distinct;
  std::vector<int> row(static_cast<std::size_t>(masks.cols()));
  for (Eigen::Index s = 0; s < masks.rows(); ++s) {
    const bool failed = masks.cols() > 0 && masks.row(s).minCoeff() < 0;
    for (Eigen::Index k = 0; k < masks.cols(); ++k) row[k] = failed ? -1 : masks(s, k);
    py::object& sets = distinct[row];
    if (!sets) sets = failed ? py::object(py::none()) : py::object(taut_tuple(row));
    rows[s] = sets;
  }
  return rows;
}

py::array_t<bool> taut_mask(const Eigen::MatrixXi& masks) {
  const Eigen::Index steps = masks.rows(), S = masks.cols();
  py::array_t<bool> out({steps, S, Eigen::Index(3)});
  bool* p = out.mutable_data();
  for (Eigen::Index s = 0; s < steps; ++s) {
    const bool failed = S > 0 && masks.row(s).minCoeff() < 0;
    for (Eigen::Index k = 0; k < S; ++k)
      for (int j = 0; j < 3; ++j) *p++ = !failed && (masks(s, k) >> j & 1);
  }
  return out;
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
