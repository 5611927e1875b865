// The pickled states of the bound classes: (layout, fields...), the layout number first,
// so a state says which layout it was written in. The package's version has said nothing
// (0.1.0 through every layout), so without the number a state of another layout would be
// read by position, wrongly. Each class's layout is here, once: the number it writes and
// reads, its fields' count, and the states its builds wrote before states were numbered
// (known by their entries; a numbered layout never has one's entries). A state whose first
// entry is an exact int (not a bool) is numbered, unless that int can be an unnumbered
// state's first field: only TaskResult's and TaskTrajectory's, a TaskKind (0 or 1), whose
// entries then tell them from layout 1 (19 and 13 against 20 and 14), and which no later
// layout's number (2 on) can be.
#pragma once

#include <pybind11/pybind11.h>

#include <cstddef>
#include <iterator>
#include <string>
#include <utility>

namespace usrt::pickle_layout {

namespace py = pybind11;

// A state written before layouts were numbered: its entries, and what it lacks against the
// current fields (nullptr: nothing, the current fields in their order, read as they are).
struct Unnumbered {
  std::size_t entries;
  const char* lacks;
  long first_ints = 0;  // its first field an int in [0, first_ints) (0: never an int)
};

struct Layout {
  const char* type;
  int number;
  std::size_t fields;  // after the number
  const char* redo;    // what to do with a state this build cannot read
  const Unnumbered* unnumbered;
  std::size_t n_unnumbered;
};

constexpr bool entries_distinct(const Layout& l) {
  for (std::size_t i = 0; i < l.n_unnumbered; ++i)
    if (l.unnumbered[i].entries == l.fields + 1) return false;
  return true;
}

// SimulationResult. Unnumbered 18 entries: from 32121ae on with T, delta and motor_T as
// (rows, 3 n_segments), converted where that is exact (expose_dynamics.cpp); from 1f147c4 on,
// the fields of layout 1 (T (N, 3, n_segments)).
inline constexpr Unnumbered kSimulationResultUnnumbered[] = {
    {11, "the motor tensions, the body's arrays and vdot were stored"},
    {12, "the body's arrays and vdot were stored"},
    {16, "the motor tensions and vdot were stored"},
    {18, nullptr},
};
inline constexpr Layout kSimulationResult{
    "SimulationResult", 1, 18, "re-run the simulation", kSimulationResultUnnumbered,
    std::size(kSimulationResultUnnumbered)};

// StaticResult: 14 entries held the motor tensions or the body wrench (two builds), not both.
inline constexpr Unnumbered kStaticResultUnnumbered[] = {
    {13, "the motor tensions and the body wrench were stored"},
    {14, "both the motor tensions and the body wrench were stored"},
    {15, nullptr},
};
inline constexpr Layout kStaticResult{"StaticResult", 1, 15, "solve it again", kStaticResultUnnumbered,
                                      std::size(kStaticResultUnnumbered)};

// StaticTrajectory: 9 entries held the motor tensions or the body wrenches (two builds).
inline constexpr Unnumbered kStaticTrajectoryUnnumbered[] = {
    {8, "the motor tensions and the body wrenches were stored"},
    {9, "both the motor tensions and the body wrenches were stored"},
    {10, nullptr},
};
inline constexpr Layout kStaticTrajectory{"StaticTrajectory", 1, 10, "solve the trajectory again",
                                          kStaticTrajectoryUnnumbered, std::size(kStaticTrajectoryUnnumbered)};

inline constexpr long kTaskKinds = 2;  // TaskKind: tip, directions (the Task states' first field)
inline constexpr Unnumbered kTaskResultUnnumbered[] = {{19, nullptr, kTaskKinds}};
inline constexpr Layout kTaskResult{"TaskResult", 1, 19, "solve the task again", kTaskResultUnnumbered,
                                    std::size(kTaskResultUnnumbered)};

inline constexpr Unnumbered kTaskTrajectoryUnnumbered[] = {{13, nullptr, kTaskKinds}};
inline constexpr Layout kTaskTrajectory{"TaskTrajectory", 1, 13, "solve the trajectory again",
                                        kTaskTrajectoryUnnumbered, std::size(kTaskTrajectoryUnnumbered)};

inline constexpr Unnumbered kTrajectoryUnnumbered[] = {{3, nullptr}};
inline constexpr Layout kTrajectory{"Trajectory", 1, 3, "make it again", kTrajectoryUnnumbered,
                                    std::size(kTrajectoryUnnumbered)};

inline constexpr Unnumbered kSimulationOptionsUnnumbered[] = {{6, nullptr}};
inline constexpr Layout kSimulationOptions{"SimulationOptions", 1, 6, "make them again",
                                           kSimulationOptionsUnnumbered, std::size(kSimulationOptionsUnnumbered)};

inline constexpr Unnumbered kStaticOptionsUnnumbered[] = {{5, nullptr}};
inline constexpr Layout kStaticOptions{"StaticOptions", 1, 5, "make them again", kStaticOptionsUnnumbered,
                                       std::size(kStaticOptionsUnnumbered)};

inline constexpr Unnumbered kTaskOptionsUnnumbered[] = {{8, nullptr}};
inline constexpr Layout kTaskOptions{"TaskOptions", 1, 8, "make them again", kTaskOptionsUnnumbered,
                                     std::size(kTaskOptionsUnnumbered)};

static_assert(entries_distinct(kSimulationResult) && entries_distinct(kStaticResult) &&
              entries_distinct(kStaticTrajectory) && entries_distinct(kTaskResult) &&
              entries_distinct(kTaskTrajectory) && entries_distinct(kTrajectory) &&
              entries_distinct(kSimulationOptions) && entries_distinct(kStaticOptions) &&
              entries_distinct(kTaskOptions));

// the state of `fields` in layout L
template <const Layout& L, class... Fields>
py::tuple state(Fields&&... fields) {
  static_assert(sizeof...(Fields) == L.fields, "the fields pickled are not the layout's");
  return py::make_tuple(L.number, std::forward<Fields>(fields)...);
}

// The fields of an unpickled `state` in this build's layout (an unnumbered state of the
// current fields as it is); ValueError naming the layout the state is in, and what it lacks
// or that another build wrote it, otherwise.
inline py::tuple fields(const py::tuple& state, const Layout& layout) {
  const std::string type = layout.type, n = std::to_string(state.size());
  const std::string reads = "this build reads layout " + std::to_string(layout.number) + " (" +
                            std::to_string(layout.fields + 1) + " entries)";
  const bool numbered = state.size() > 0 && PyLong_CheckExact(state[0].ptr());
  const bool ours = numbered && py::int_(layout.number).equal(state[0]);
  if (ours && state.size() == layout.fields + 1)
    return state[py::slice(1, static_cast<py::ssize_t>(state.size()), 1)].cast<py::tuple>();
  long first = -1;  // the first entry as an int, when it is one that fits a long
  if (numbered) {
    first = PyLong_AsLong(state[0].ptr());
    if (first == -1 && PyErr_Occurred()) PyErr_Clear();
  }
  for (std::size_t i = 0; i < layout.n_unnumbered; ++i) {
    const Unnumbered& u = layout.unnumbered[i];
    if (u.entries != state.size() || (numbered && !(0 <= first && first < u.first_ints))) continue;
    if (u.lacks == nullptr) return state;
    throw py::value_error(type + ": the unpickled state has " + n + " entries and no layout number: written by a " +
                          "build before " + u.lacks + "; " + layout.redo);
  }
  if (!numbered)
    throw py::value_error(type + ": the unpickled state has " + n + " entries and no layout number, a layout no " +
                          "build wrote; " + reads);
  if (!ours)
    throw py::value_error(type + ": the unpickled state is in layout " + py::str(state[0]).cast<std::string>() +
                          ", written by another build; " + reads + "; " + layout.redo +
                          " (or unpickle it where it was written)");
  throw py::value_error(type + ": the unpickled state is in layout " + std::to_string(layout.number) + " but has " + n +
                        " entries, not " + std::to_string(layout.fields + 1) + " (damaged)");
}

}  // namespace usrt::pickle_layout
