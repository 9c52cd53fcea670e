// numpy -> ArrayView: float32/float64 (int32/int64 for kinds) in native byte order, the
// components of one particle adjacent and a positive element stride of at least one element are
// read in place; anything else is converted once into a packed array that the frame keeps.
#include "arrays.hpp"
#include <sstream>

namespace fluidray::python {

namespace {

enum class Family { Float, Int };

std::string shape_text(const py::array& a) {
    std::ostringstream s;
    s << "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d)
        s << (d ? ", " : "") << a.shape(d);
    s << (a.ndim() == 1 ? ",)" : ")");
    return s.str();
}

// The scalar type the library reads this dtype as, or false when it needs a conversion.
bool native_type(const py::array& a, Family family, ScalarType& type) {
    const py::dtype dt = a.dtype();
    if (dt.byteorder() == '>') return false; // big-endian on this little-endian machine
    const char k = dt.kind();
    const auto size = dt.itemsize();
    if (family == Family::Float && k == 'f' && (size == 4 || size == 8)) {
        type = size == 4 ? ScalarType::Float32 : ScalarType::Float64;
        return true;
    }
    if (family == Family::Int && k == 'i' && (size == 4 || size == 8)) {
        type = size == 4 ? ScalarType::Int32 : ScalarType::Int64;
        return true;
    }
    return false;
}

// A view of `obj` as `rows` elements of `components` scalars (components 1: a 1-D array, or
// (N, 1); 3: (N, 3)). rows < 0: taken from the array (positions set the count).
ArrayView view_of(const py::object& obj, const std::string& label, int components,
                  Family family, py::ssize_t& rows, NumpyFrame& out) {
    py::array a = py::array::ensure(obj);
    if (!a) throw py::value_error(label + " must be an array, got " + std::string(py::str(obj.get_type())));
    const char k = a.dtype().kind();
    if (family == Family::Float && k != 'f' && k != 'i' && k != 'u')
        throw py::value_error(label + " must hold real numbers, got dtype " +
                              std::string(py::str(a.dtype())));
    if (family == Family::Int && k != 'i' && k != 'u')
        throw py::value_error(label + " must hold integers, got dtype " +
                              std::string(py::str(a.dtype())));
    const bool vector = components > 1;
    const bool shape_ok = vector ? (a.ndim() == 2 && a.shape(1) == components)
                                 : (a.ndim() == 1 || (a.ndim() == 2 && a.shape(1) == 1));
    if (!shape_ok)
        throw py::value_error(label + " must have shape " +
                              (vector ? "(N, " + std::to_string(components) + ")" : std::string("(N,)")) +
                              ", got " + shape_text(a));
    const py::ssize_t n = a.shape(0);
    if (rows < 0) rows = n;
    if (n != rows)
        throw py::value_error(label + " has " + std::to_string(n) + " rows, positions has " +
                              std::to_string(rows));

    ScalarType type = ScalarType::Float64;
    const bool native = native_type(a, family, type);
    const auto item = static_cast<py::ssize_t>(native ? a.itemsize() : 0);
    const py::ssize_t element = item * components;
    const bool adjacent = a.ndim() == 1 || a.shape(1) == 1 || a.strides(1) == item;
    // The library takes element strides of at least one element (0 means packed to it).
    const bool stride_ok = n <= 1 || a.strides(0) >= element;
    const bool aligned = (reinterpret_cast<std::uintptr_t>(a.data()) % (item ? item : 1)) == 0;
    const bool copy = !(native && adjacent && stride_ok && aligned);
    if (copy) {
        const py::module_ np = py::module_::import("numpy");
        const char* dtype = family == Family::Int ? "int32" : (type == ScalarType::Float32 && native ? "float32" : "float64");
        a = np.attr("ascontiguousarray")(a, py::arg("dtype") = dtype);
        native_type(a, family, type);
    }
    out.keep.push_back(a);
    out.copied.emplace_back(label, copy);
    ArrayView v;
    v.data = a.data();
    v.type = type;
    v.components = components;
    v.stride = n <= 1 ? 0 : static_cast<std::ptrdiff_t>(a.strides(0));
    return v;
}

} // namespace

NumpyFrame numpy_frame(const py::object& positions, const py::object& h,
                       const py::object& velocities, const py::object& kinds,
                       const py::object& attributes) {
    NumpyFrame out;
    ParticleFrame& f = out.frame;
    py::ssize_t rows = -1;
    f.position = view_of(positions, "positions", 3, Family::Float, rows, out);
    f.count = static_cast<std::size_t>(rows);
    if (h.is_none())
        throw py::value_error("h is required: a constant smoothing length or an (N,) array");
    const py::array h_array = py::array::ensure(h);
    if (py::isinstance<py::float_>(h) || py::isinstance<py::int_>(h) ||
        (h_array && h_array.ndim() == 0)) { // a number, a numpy scalar or a 0-d array
        f.constant_h = py::float_(h).cast<double>();
        // The library checks a constant h as it checks every entry of an array (validate).
    } else {
        f.smoothing_length = view_of(h, "h", 1, Family::Float, rows, out);
    }
    if (!velocities.is_none()) f.velocity = view_of(velocities, "velocities", 3, Family::Float, rows, out);
    if (!kinds.is_none()) f.kind = view_of(kinds, "kinds", 1, Family::Int, rows, out);
    if (!attributes.is_none()) {
        if (!py::isinstance<py::dict>(attributes))
            throw py::value_error("attributes must be a dict of name -> (N,) or (N, 3) array");
        for (const auto& item : attributes.cast<py::dict>()) {
            const std::string name = py::str(item.first);
            if (name.empty()) throw py::value_error("attribute names must not be empty");
            const py::array a = py::array::ensure(item.second);
            const int comps = a && a.ndim() == 2 ? static_cast<int>(a.shape(1)) : 1;
            f.attributes.push_back(
                {name, view_of(py::reinterpret_borrow<py::object>(item.second),
                               "attribute '" + name + "'", comps, Family::Float, rows, out)});
        }
    }
    return out;
}

} // namespace fluidray::python
