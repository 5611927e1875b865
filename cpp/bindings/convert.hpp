// NumPy <-> Eigen at the Python boundary: shapes and finiteness are checked here, with
// the argument's name in the message (ValueError); results are C-contiguous float64.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <string>
#include <vector>

namespace usrt::py_convert {

namespace py = pybind11;
using CArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string shape_of(const py::array& a);

// Refuses booleans, strings and complex numbers (and arrays of them), which NumPy would
// convert; ValueError "<name>: expected real numbers, got ...".
void require_real(const py::handle& obj, const std::string& name);

// 1-D array of n finite values.
Eigen::VectorXd vector(const py::handle& obj, const char* name, Eigen::Index n);
// 2-D array (rows, cols) of finite values.
Eigen::MatrixXd matrix(const py::handle& obj, const char* name, Eigen::Index rows, Eigen::Index cols);
// (steps, *shape) array of finite values as steps x prod(shape), each step in C order
Eigen::MatrixXd steps(const py::handle& obj, const char* name, const std::vector<Eigen::Index>& shape);
// 3-D array (steps, rows, cols) flattened to steps x (rows cols), column-major per step
// ((rows, cols) stored as [cable j, segment k] -> column 3k + j).
Eigen::MatrixXd stack(const py::handle& obj, const char* name, Eigen::Index rows, Eigen::Index cols);

py::array_t<double> to_numpy(const Eigen::VectorXd& v);
py::array_t<double> to_numpy(const Eigen::MatrixXd& m);
// steps x (rows cols) back to (steps, rows, cols)
py::array_t<double> to_numpy_stack(const Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols);

// As to_numpy and to_numpy_stack, without a copy: the array takes the matrix's buffer
// (reordered in place into C order) and frees it when it goes; `m` is left empty. A long
// run's result then exists once, not once in the engine's matrices and once in NumPy's.
py::array_t<double> take_numpy(Eigen::MatrixXd&& m);
py::array_t<double> take_numpy(Eigen::VectorXd&& v);
py::array_t<double> take_numpy_stack(Eigen::MatrixXd&& m, Eigen::Index rows, Eigen::Index cols);

// An unpickled state tuple of `size` entries; ValueError naming `type` otherwise.
void check_state(const py::tuple& state, std::size_t size, const char* type);

// Taut sets (taut_sets.hpp) as Python sees them: per segment, a tuple of the taut cables'
// numbers in ascending order -- (1, 2), (3,), () for none.
py::tuple taut_tuple(int mask);
py::tuple taut_tuple(const std::vector<int>& masks);  // one per segment
// per row of `masks` (rows x n_segments, -1 on a failed row): the row's tuple, None where it
// failed; rows with the same sets share one tuple (a long run has a handful of distinct rows)
py::list taut_rows(const Eigen::MatrixXi& masks);
// the same as a (rows, n_segments, 3) bool array, True where cable j + 1 of segment k + 1 is
// taut (none on a failed row): the form usrt.taut_sets and a Solution hold
py::array_t<bool> taut_mask(const Eigen::MatrixXi& masks);
// from one sequence of cable numbers (1..3) per segment; ValueError naming `name` otherwise
std::vector<int> taut_masks(const py::handle& sets, int n_segments, const char* name);

}  // namespace usrt::py_convert
