// usrt.Parameters: every field of usrt::Parameters as a snake_case property. A setter
// validates the whole set on a copy and commits only if it passes, so a Parameters
// object is always valid; the keyword constructor applies all fields, then validates.
// Equality, the repr and pickling go through the field table, so a field added to it
// takes part in all three. Tail.params is a ReadOnlyParameters: its setters raise, since
// the tail's model was built from it and would not see the change.
#include <pybind11/stl.h>

#include <functional>
#include <string>
#include <vector>

#include "convert.hpp"
#include "usrt/parameters.hpp"

namespace usrt {

namespace py = pybind11;
using py_convert::CArray;

namespace {

struct Field {
  const char* name;
  const char* doc;
  std::function<py::object(const Parameters&)> get;
  std::function<void(Parameters&, const py::handle&)> set;
};

CArray numbers(const py::handle& v, const char* name, int ndim) {
  py_convert::require_real(v, std::string("Parameters.") + name);
  CArray a = CArray::ensure(v);
  if (!a || a.ndim() != ndim)
    throw py::value_error(std::string("Parameters.") + name + ": expected " +
                          (ndim == 0 ? "a number" : ndim == 1 ? "a sequence of numbers" : "rows of numbers"));
  return a;
}

Field scalar(const char* name, const char* doc, double Parameters::*member) {
  return {name, doc, [member](const Parameters& p) { return py::object(py::float_(p.*member)); },
          [member, name](Parameters& p, const py::handle& v) { p.*member = numbers(v, name, 0).data()[0]; }};
}

Field per_link(const char* name, const char* doc, std::vector<double> Parameters::*member) {
  return {name, doc,
          [member](const Parameters& p) {
            return py::object(py_convert::to_numpy(Eigen::VectorXd(
                Eigen::Map<const Eigen::VectorXd>((p.*member).data(), (p.*member).size()))));
          },
          [member, name](Parameters& p, const py::handle& v) {
            const CArray a = numbers(v, name, 1);
            p.*member = std::vector<double>(a.data(), a.data() + a.size());
          }};
}

Field vector3(const char* name, const char* doc, Eigen::Vector3d Parameters::*member) {
  return {name, doc, [member](const Parameters& p) { return py::object(py_convert::to_numpy(Eigen::VectorXd(p.*member))); },
          [member, name](Parameters& p, const py::handle& v) {
            const CArray a = numbers(v, name, 1);
            if (a.size() != 3)
              throw py::value_error(std::string("Parameters.") + name + ": expected 3 values (x, y, z), got " +
                                    std::to_string(a.size()));
            p.*member = Eigen::Vector3d(a.data()[0], a.data()[1], a.data()[2]);
          }};
}

const std::vector<Field>& fields() {
  static const std::vector<Field> table = {
      scalar("l_j2j", "joint i to joint i+1, m", &Parameters::l_j2j),
      scalar("l_h2h0", "hole-to-hole distance at q = 0, m", &Parameters::l_h2h0),
      scalar("l_j2d", "joint i to disk i centre, m", &Parameters::l_j2d),
      scalar("l_j2c", "joint i to link i centre of mass, m", &Parameters::l_j2c),
      scalar("l_d2j0", "disk 0 centre to joint 1, m", &Parameters::l_d2j0),
      scalar("r_hl", "cable routing-hole radius, m", &Parameters::r_hl),
      per_link("mass", "link masses, kg (their number sets the number of links)", &Parameters::mass),
      {"inertia", "(n_links, 3) principal inertias Ixx, Iyy, Izz about each COM, kg m^2",
       [](const Parameters& p) {
         Eigen::MatrixXd m(p.inertia.size(), 3);
         for (std::size_t i = 0; i < p.inertia.size(); ++i) m.row(i) = p.inertia[i].transpose();
         return py::object(py_convert::to_numpy(m));
       },
       [](Parameters& p, const py::handle& v) {
         const CArray a = numbers(v, "inertia", 2);
         if (a.shape(1) != 3)
           throw py::value_error("Parameters.inertia: expected shape (n_links, 3), got " + py_convert::shape_of(a));
         p.inertia.assign(a.shape(0), Eigen::Vector3d::Zero());
         for (py::ssize_t i = 0; i < a.shape(0); ++i)
           p.inertia[i] = Eigen::Vector3d(a.data()[3 * i], a.data()[3 * i + 1], a.data()[3 * i + 2]);
       }},
      scalar("g", "gravitational acceleration along -e_x, m/s^2", &Parameters::g),
      vector3("p1", "extension-spring anchor on disk i-1 (disk i-1 frame), m", &Parameters::p1),
      vector3("p2", "extension-spring anchor on disk i (disk i frame), m", &Parameters::p2),
      scalar("l_spg0", "extension-spring unloaded length, m", &Parameters::l_spg0),
      scalar("f_spg0", "extension-spring pretension, N", &Parameters::f_spg0),
      per_link("k_ex", "extension-spring stiffness per joint, N/m", &Parameters::k_ex),
      per_link("k_cp", "compression-spring stiffness per joint, N m/rad", &Parameters::k_cp),
      per_link("c_dmp", "joint damping per joint, N m s/rad", &Parameters::c_dmp),
      scalar("beta_lim", "bend angle where the joint stop engages, rad", &Parameters::beta_lim),
      scalar("k0", "joint-stop stiffness, N m/rad", &Parameters::k0),
      scalar("c1", "joint-stop damping slope, N m s/rad^2", &Parameters::c1),
      scalar("kp", "constraint stabilisation gain on position, 1/s^2", &Parameters::kp),
      scalar("kv", "constraint stabilisation gain on velocity, 1/s", &Parameters::kv),
      scalar("mu_cable", "friction coefficient of the cables in their routing holes (capstan; 0: frictionless)",
             &Parameters::mu_cable),
      scalar("v_eps", "cable speed over which the friction's sliding direction turns (tanh), m/s",
             &Parameters::v_eps),
      {"tie_off", "disk (1-based) at which each segment's three cables end",
       [](const Parameters& p) { return py::object(py::cast(p.tie_off)); },
       [](Parameters& p, const py::handle& v) {
         py_convert::require_real(v, "Parameters.tie_off");
         try {
           p.tie_off = v.cast<std::vector<int>>();
         } catch (const py::cast_error&) {
           throw py::value_error("Parameters.tie_off: expected a sequence of disk indices (integers)");
         }
       }},
  };
  return table;
}

const Field& find_field(const std::string& name) {
  for (const Field& f : fields())
    if (name == f.name) return f;
  std::vector<std::string> names;
  for (const Field& f : fields()) names.emplace_back(f.name);
  const py::object close = py::module_::import("difflib").attr("get_close_matches")(name, names, 1);
  std::string hint = py::len(close) ? "; did you mean '" + close.attr("__getitem__")(0).cast<std::string>() + "'?" : "";
  throw py::value_error("Parameters: unknown field '" + name + "'" + hint);
}

// the fields given (a dict or kwargs) applied to a copy of p, validated as a whole
Parameters with_fields(Parameters p, const py::dict& fields) {
  for (const auto& item : fields) find_field(item.first.cast<std::string>()).set(p, item.second);
  p.validate();
  return p;
}

py::dict field_dict(const Parameters& p) {
  py::dict d;
  for (const Field& f : fields()) d[f.name] = f.get(p);
  return d;
}

// a field's value as plain Python (arrays as nested lists), for the repr
py::object plain(const py::object& v) { return py::isinstance<py::array>(v) ? v.attr("tolist")() : v; }

}  // namespace

// Tail.params: a copy of the tail's parameters whose fields cannot be assigned
struct ReadOnlyParameters : Parameters {
  explicit ReadOnlyParameters(const Parameters& p) : Parameters(p) {}
};

py::object read_only_parameters(const Parameters& p) { return py::cast(ReadOnlyParameters(p)); }

void expose_parameters(py::module_& m) {
  auto cls = py::class_<Parameters>(m, "Parameters", R"doc(
Physical parameters of a USRT (docs/model.md section 4), SI units, with its defaults.

Every field is a property; assigning one re-validates the whole set and raises
ValueError naming the field if it is invalid (the object is left unchanged). To change
the number of links, pass all per-link fields at once: Parameters(mass=..., inertia=...,
k_ex=..., k_cp=..., c_dmp=..., tie_off=...). Two Parameters are equal when every field
is; they pickle (multiprocessing, Dask) as their fields.
)doc");
  cls.def(py::init([](const py::kwargs& kw) { return with_fields(Parameters(), kw); }),
          "Parameters(**fields): the defaults of docs/model.md section 4, overridden by any keyword fields.");
  for (const Field& f : fields()) {
    const Field* fp = &f;
    cls.def_property(
        f.name, [fp](const Parameters& p) { return fp->get(p); },
        [fp](Parameters& p, const py::handle& v) {
          Parameters staged = p;
          fp->set(staged, v);
          staged.validate();
          p = staged;
        },
        f.doc);
  }
  cls.def_property_readonly("n_links", &Parameters::n_links);
  cls.def_property_readonly("n_segments", &Parameters::n_segments);
  cls.def_property_readonly_static("field_names", [](const py::object&) {
    py::list names;
    for (const Field& f : fields()) names.append(f.name);
    return py::tuple(names);
  });
  cls.def("to_dict", &field_dict, "All fields as a dict of floats, arrays and lists.");
  cls.def("copy", [](const Parameters& p) { return Parameters(p); }, "A copy, its fields settable.");
  cls.def("__copy__", [](const Parameters& p) { return Parameters(p); });
  cls.def("__deepcopy__", [](const Parameters& p, const py::dict&) { return Parameters(p); });
  cls.def(
      "__eq__",
      [](const Parameters& a, const py::object& other) -> py::object {
        if (!py::isinstance<Parameters>(other)) return py::reinterpret_borrow<py::object>(Py_NotImplemented);
        const Parameters& b = other.cast<const Parameters&>();
        const py::object equal = py::module_::import("numpy").attr("array_equal");
        for (const Field& f : fields())
          if (!equal(f.get(a), f.get(b)).cast<bool>()) return py::bool_(false);
        return py::bool_(true);
      },
      py::is_operator(), "Equal when every field is (exactly).");
  cls.attr("__hash__") = py::none();  // mutable
  // pickled as its fields, by name, and validated when unpickled
  cls.def(py::pickle(&field_dict,
                     [](const py::dict& state) { return with_fields(Parameters(), state); }));
  cls.def("__repr__", [](const Parameters& p) {
    std::string out = "usrt.Parameters(";
    for (const Field& f : fields())
      out += std::string(&f == &fields().front() ? "" : ", ") + f.name + "=" +
             py::repr(plain(f.get(p))).cast<std::string>();
    return out + ")";
  });

  auto frozen = py::class_<ReadOnlyParameters, Parameters>(m, "ReadOnlyParameters", R"doc(
Tail.params: the parameters the tail was built from. Its fields cannot be assigned (the
tail would not see the change); change a copy and build a new tail:
p = tail.params.copy(); p.g = 0.0; tail = usrt.Tail(p).
)doc");
  frozen.def(py::pickle(&field_dict,
                        [](const py::dict& state) { return ReadOnlyParameters(with_fields(Parameters(), state)); }));
  for (const Field& f : fields()) {
    const Field* fp = &f;
    frozen.def_property(
        f.name, [fp](const Parameters& p) { return fp->get(p); },
        [fp](Parameters&, const py::handle&) {
          throw py::attribute_error(std::string("Tail.params.") + fp->name +
                                    ": the parameters of a Tail are read-only (its model is built from them); "
                                    "change a copy and build a new tail: p = tail.params.copy(); p." + fp->name +
                                    " = ...; tail = usrt.Tail(p)");
        },
        f.doc);
  }
  m.attr("DEFAULT_K_CP") = Parameters::default_k_cp();
}

}  // namespace usrt
