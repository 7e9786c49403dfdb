// wbc._native: the native tick behind nanobind (wbc/native.py is its Python side).  Only nanobind and
// Eigen here; pinocchio lives in state.cpp, proxsuite and eiquadprog in solvers.cpp.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "tick.hpp"

// numpy's C API (an OK tick's record, OkRecord, and the in-place reads of numpy arrays, Float64Buffer)
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using Array = nb::ndarray<double, nb::c_contig, nb::device::cpu>;

/// The data of ``obj`` when it is C-contiguous float64 (``ok``; else none, and no Python error set): a numpy
/// array that is also aligned and in the machine's byte order is read in place (what its buffer would
/// give), anything else through the buffer it exports, released at the end of the scope.  The per-tick reads
/// of arrays (q, v, references, measured forces) go through this instead of nanobind's ndarray caster, which
/// costs more per call.  ``obj`` must outlive this object (the caller's reference).
class Float64Buffer {
 public:
  explicit Float64Buffer(PyObject* obj) {
    if (PyArray_Check(obj)) {
      auto* a = reinterpret_cast<PyArrayObject*>(obj);
      if (PyArray_TYPE(a) == NPY_DOUBLE && PyArray_IS_C_CONTIGUOUS(a) && PyArray_ISALIGNED(a) &&
          PyArray_ISNOTSWAPPED(a)) {
        ok = true;
        data_ = PyArray_DATA(a);
        ndim_ = PyArray_NDIM(a);
        static_assert(sizeof(npy_intp) == sizeof(Py_ssize_t), "numpy's dimensions are Py_ssize_t");
        shape_ = reinterpret_cast<const Py_ssize_t*>(PyArray_DIMS(a));
        return;
      }
    }
    if (!PyObject_CheckBuffer(obj)) return;
    if (PyObject_GetBuffer(obj, &b_, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) != 0) {
      PyErr_Clear();
      return;
    }
    held_ = true;
    ok = b_.itemsize == 8 && b_.format && std::strcmp(b_.format, "d") == 0;
    data_ = b_.buf;
    ndim_ = b_.ndim;
    shape_ = b_.shape;
  }
  ~Float64Buffer() {
    if (held_) PyBuffer_Release(&b_);
  }
  Float64Buffer(const Float64Buffer&) = delete;
  Float64Buffer& operator=(const Float64Buffer&) = delete;

  /// ok and of exactly this shape
  bool has_shape(const std::vector<Py_ssize_t>& shape) const {
    if (!ok || ndim_ != static_cast<int>(shape.size())) return false;
    for (int i = 0; i < ndim_; ++i)
      if (shape_[i] != shape[static_cast<size_t>(i)]) return false;
    return true;
  }
  bool is_vector(Py_ssize_t n) const { return ok && ndim_ == 1 && shape_[0] == n; }
  /// ok, with rows of this shape: (rows(), *shape)
  bool has_rows_of(const std::vector<Py_ssize_t>& shape) const {
    if (!ok || ndim_ != static_cast<int>(shape.size()) + 1) return false;
    for (size_t i = 0; i < shape.size(); ++i)
      if (shape_[i + 1] != shape[i]) return false;
    return true;
  }
  Py_ssize_t rows() const { return shape_[0]; }
  const double* data() const { return static_cast<const double*>(data_); }

  bool ok = false;

 private:
  Py_buffer b_{};
  bool held_ = false;
  void* data_ = nullptr;
  int ndim_ = 0;
  const Py_ssize_t* shape_ = nullptr;
};

/// q or v of a tick: a C-contiguous float64 vector of n entries (TypeError otherwise, ValueError on its size).
const double* state_vector(const Float64Buffer& b, Py_ssize_t n, const char* name) {
  if (b.is_vector(n)) return b.data();
  if (!b.ok) throw nb::type_error((std::string(name) + " must be a C-contiguous float64 array").c_str());
  throw std::invalid_argument(std::string(name) + " must be a vector of " + std::to_string(n) + " entries");
}

/// A piece's parameters from the dict wbc/native.py writes: str values, or float64 arrays (C order).
wbc::Params to_params(const nb::dict& d) {
  wbc::Params p;
  for (auto [key, value] : d) {
    const std::string k = nb::cast<std::string>(key);
    wbc::Param item;
    if (nb::isinstance<nb::str>(value)) {
      item.is_text = true;
      item.text = nb::cast<std::string>(value);
    } else {
      auto arr = nb::cast<nb::ndarray<const double, nb::c_contig, nb::device::cpu>>(value);
      item.data.assign(arr.data(), arr.data() + arr.size());
      for (size_t i = 0; i < arr.ndim(); ++i) item.shape.push_back(static_cast<long>(arr.shape(i)));
    }
    p.items[k] = std::move(item);
  }
  p.kind = p.text("kind");
  p.name = p.text("name");
  return p;
}

std::vector<wbc::Params> to_params(const nb::list& l) {
  std::vector<wbc::Params> out;
  for (auto item : l) out.push_back(to_params(nb::cast<nb::dict>(item)));
  return out;
}

/// The proxsuite settings from the dict wbc/native.py writes (eps_abs, max_iter, max_iter_in, eps_gap).
wbc::SolverSettings to_settings(const nb::dict& d) {
  wbc::SolverSettings s;
  for (auto [key, value] : d) {
    const std::string k = nb::cast<std::string>(key);
    if (k == "eps_abs")
      s.eps_abs = nb::cast<double>(value);
    else if (k == "max_iter")
      s.max_iter = nb::cast<int>(value);
    else if (k == "max_iter_in")
      s.max_iter_in = nb::cast<int>(value);
    else if (k == "eps_gap")
      s.eps_gap = nb::cast<double>(value);
    else
      throw std::invalid_argument("unknown solver setting '" + k + "'");
  }
  return s;
}

/// A copy of an Eigen matrix as a C-ordered numpy array (for the rare export to Python).
nb::object to_numpy(const Eigen::MatrixXd& m) {
  const size_t rows = static_cast<size_t>(m.rows()), cols = static_cast<size_t>(m.cols());
  auto* data = new double[rows * cols];
  for (size_t i = 0; i < rows; ++i)
    for (size_t j = 0; j < cols; ++j) data[i * cols + j] = m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return nb::cast(nb::ndarray<nb::numpy, double>(data, {rows, cols}, owner));
}

nb::object to_numpy(const Eigen::VectorXd& v) {
  const size_t n = static_cast<size_t>(v.size());
  auto* data = new double[n];
  for (size_t i = 0; i < n; ++i) data[i] = v[static_cast<Eigen::Index>(i)];
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return nb::cast(nb::ndarray<nb::numpy, double>(data, {n}, owner));
}

/// Where one array input goes: a C-contiguous float64 view into the input buffer (``view``, for numpy's own
/// assignment) and its data, shape and size.
struct Target {
  nb::object view;
  double* data = nullptr;
  std::vector<Py_ssize_t> shape;
  size_t size = 0;

  explicit Target(nb::handle v) : view(nb::borrow(v)) {
    auto arr = nb::cast<Array>(v, false);  // never a converted copy: the view itself
    data = arr.data();
    size = arr.size();
    for (size_t i = 0; i < arr.ndim(); ++i) shape.push_back(static_cast<Py_ssize_t>(arr.shape(i)));
  }
};

/// A wbc.reference.SampledReference read in C++: ``ref(t)`` is row k of each table, k = round((t - t0) / dt)
/// (halves to even, as Python's round and std::nearbyint in the default rounding mode) clipped to [0, last].
struct Sampled {
  nb::object ref;     // the reference these numbers are of (None: none)
  nb::object tables;  // its tuple of read-only tables, kept alive with the pointers below
  double t0 = 0.0, dt = 1.0;
  double last = 0.0;  // the last row's index
  std::vector<const double*> data;
  std::vector<size_t> row;  // entries per row of each table

  /// Take ``ref`` (an exact SampledReference) when each of its tables is a C-contiguous float64 array whose rows
  /// have the shape of the matching view (as many tables as views); false (and nothing kept) otherwise.  The
  /// tables' data stay where they are while ``tables`` holds them (read-only numpy arrays, never resized).
  bool bind(nb::handle candidate, const std::vector<Target>& views) {
    nb::object tuple = candidate.attr("tables");
    if (!PyTuple_CheckExact(tuple.ptr()) || static_cast<size_t>(PyTuple_GET_SIZE(tuple.ptr())) != views.size())
      return false;
    Sampled s;
    for (size_t i = 0; i < views.size(); ++i) {
      const Float64Buffer table(PyTuple_GET_ITEM(tuple.ptr(), static_cast<Py_ssize_t>(i)));
      if (!table.has_rows_of(views[i].shape) || table.rows() < 1) return false;
      if (i > 0 && static_cast<double>(table.rows()) != s.last + 1.0) return false;
      s.last = static_cast<double>(table.rows()) - 1.0;
      s.data.push_back(table.data());
      s.row.push_back(views[i].size);
    }
    s.t0 = nb::cast<double>(candidate.attr("t0"));
    s.dt = nb::cast<double>(candidate.attr("dt"));
    s.tables = tuple;
    s.ref = nb::borrow(candidate);
    *this = std::move(s);
    return true;
  }

  /// Row k at time t into the views (SampledReference.index's rule); nothing at a non-finite t, which the tick
  /// refuses before it reads any input (NONFINITE_STATE), as the Python path refuses it before any reference.
  void write(double t, const std::vector<Target>& views) const {
    if (!std::isfinite(t)) return;
    const double k = (t - t0) / dt;
    const size_t i = static_cast<size_t>(k <= 0.0 ? 0.0 : (k >= last ? last : std::nearbyint(k)));
    for (size_t j = 0; j < views.size(); ++j) std::memcpy(views[j].data, data[j] + i * row[j], row[j] * sizeof(double));
  }
};

/// The numbers Python's pieces give each tick, read in C++ from the pieces themselves (wbc/native.py builds
/// the lists, ``NativeQP``), with the semantics of the Python statements in the comments: any exception they
/// raise propagates unchanged, and every assignment that is not a plain copy (another dtype or shape, a
/// non-contiguous array, a list) is numpy's own ``view[:] = value``.
struct InputWriter {
  struct Scalar {  // slot = float(piece.a.b) (``truth``: slot = 1.0 if piece.a else 0.0)
    nb::object piece;
    std::vector<nb::object> path;
    double* slot;
    bool truth;
  };
  struct LiveArray {  // value = piece.a; if value is not last: view[:] = value; last = value
    nb::object piece;
    std::vector<nb::object> path;
    Target target;
    nb::object last;
  };
  struct Reference {  // ref = piece.attr; unless ref is written: value = ref(t), written into the views
                      // (more than one: p, v, a = value, each into its view)
    nb::object piece, attr;
    std::vector<Target> views;
    nb::object views_tuple;
    nb::object written;
    Sampled sampled;  // the SampledReference ref was last, read in C++
  };
  struct Measured {  // m = measured.get(name): flag = 0.0 if m is None, else force[:] = m and flag = 1.0
    nb::object name;
    Target force;
    double* flag;
  };

  double* buffer = nullptr;
  std::vector<Scalar> scalars;
  std::vector<LiveArray> arrays;
  std::vector<Reference> references;
  std::vector<Measured> measured;
  nb::object constant_type;  // wbc.reference.ConstantReference: written once while it is the same object
  nb::object sampled_type;   // wbc.reference.SampledReference: sampled here instead of called
  nb::object silence, restore;  // wbc.controller.silence_float_errors, restore_float_errors (Silenced)
  nb::object assign_parts;   // Python's unpacking of a value that is not a tuple of the views' count
  nb::object all;            // slice(None)

  static std::vector<nb::object> attribute_path(const std::string& dotted) {
    std::vector<nb::object> out;
    size_t start = 0;
    while (true) {
      const size_t dot = dotted.find('.', start);
      out.push_back(nb::str(dotted.substr(start, dot == std::string::npos ? std::string::npos : dot - start).c_str()));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    return out;
  }

  static PyObject* get(PyObject* piece, const std::vector<nb::object>& path) {  // a new reference
    PyObject* obj = piece;
    Py_INCREF(obj);
    for (const auto& name : path) {
      PyObject* next = PyObject_GetAttr(obj, name.ptr());
      Py_DECREF(obj);
      if (!next) throw nb::python_error();
      obj = next;
    }
    return obj;
  }

  /// numpy's floating-point errors silenced from ``enter`` (called before any Python code of the tick's
  /// inputs: a reference's call, a conversion, an assignment left to numpy) to the end of ``write``: a tick
  /// whose inputs are all plain numbers, C-contiguous float64 arrays, constant and sampled references runs no
  /// Python code and pays nothing.  ``silence`` and ``restore`` are wbc.controller's silence_float_errors and
  /// restore_float_errors.
  struct Silenced {
    const nb::object &silence, &restore;
    nb::object token;

    void enter() {
      if (token.is_valid()) return;
      token = nb::steal(PyObject_CallNoArgs(silence.ptr()));
      if (!token.is_valid()) throw nb::python_error();
    }
    ~Silenced() {
      if (!token.is_valid()) return;
      PyObject* out = PyObject_CallOneArg(restore.ptr(), token.ptr());
      if (out)
        Py_DECREF(out);
      else
        PyErr_Clear();  // a destructor does not throw (and the state it restores is numpy's own)
    }
  };

  /// target[:] = value: a copy when value exports a C-contiguous float64 buffer of the target's shape, else numpy.
  void assign(const Target& target, PyObject* value, Silenced& quiet) const {
    {
      const Float64Buffer b(value);
      if (b.has_shape(target.shape)) {
        std::memmove(target.data, b.data(), target.size * sizeof(double));
        return;
      }
    }
    quiet.enter();
    if (PyObject_SetItem(target.view.ptr(), all.ptr(), value) != 0) throw nb::python_error();
  }

  void write(double t, nb::handle measured_forces) {
    Silenced quiet{silence, restore, nb::object()};
    buffer[0] = t;
    for (const auto& s : scalars) {
      PyObject* value = get(s.piece.ptr(), s.path);
      const bool plain = s.truth ? PyBool_Check(value) : PyFloat_CheckExact(value);  // no Python code to run
      if (plain) {
        *s.slot = s.truth ? (value == Py_True ? 1.0 : 0.0) : PyFloat_AS_DOUBLE(value);
        Py_DECREF(value);
        continue;
      }
      quiet.enter();
      if (s.truth) {
        const int truth = PyObject_IsTrue(value);
        Py_DECREF(value);
        if (truth < 0) throw nb::python_error();
        *s.slot = truth ? 1.0 : 0.0;
      } else {
        PyObject* number = PyNumber_Float(value);
        Py_DECREF(value);
        if (!number) throw nb::python_error();
        *s.slot = PyFloat_AS_DOUBLE(number);
        Py_DECREF(number);
      }
    }
    for (auto& a : arrays) {
      nb::object value = nb::steal(get(a.piece.ptr(), a.path));
      if (value.ptr() != a.last.ptr()) {  // a new array (a mutation in place of the same array is not seen)
        assign(a.target, value.ptr(), quiet);
        a.last = value;
      }
    }
    nb::object time;
    for (auto& r : references) {
      nb::object ref = nb::steal(PyObject_GetAttr(r.piece.ptr(), r.attr.ptr()));
      if (!ref.is_valid()) throw nb::python_error();
      if (ref.ptr() == r.written.ptr()) continue;
      if (ref.ptr() == r.sampled.ref.ptr() ||
          (Py_TYPE(ref.ptr()) == reinterpret_cast<PyTypeObject*>(sampled_type.ptr()) && r.sampled.bind(ref, r.views))) {
        r.sampled.write(t, r.views);
        r.written = nb::none();
        continue;
      }
      if (!time.is_valid()) time = nb::float_(t);
      quiet.enter();
      nb::object value = nb::steal(PyObject_CallOneArg(ref.ptr(), time.ptr()));
      if (!value.is_valid()) throw nb::python_error();
      if (r.views.size() == 1) {
        assign(r.views[0], value.ptr(), quiet);
      } else if (PyTuple_CheckExact(value.ptr()) && static_cast<size_t>(PyTuple_GET_SIZE(value.ptr())) == r.views.size()) {
        for (size_t i = 0; i < r.views.size(); ++i)
          assign(r.views[i], PyTuple_GET_ITEM(value.ptr(), static_cast<Py_ssize_t>(i)), quiet);
      } else {  // unpacked as the Python pieces unpack it (a ValueError when the count differs)
        assign_parts(r.views_tuple, value);
      }
      const int constant = PyObject_IsInstance(ref.ptr(), constant_type.ptr());
      if (constant < 0) throw nb::python_error();
      if (constant)
        r.written = ref;
      else
        r.written = nb::none();
    }
    const bool exact_dict = PyDict_CheckExact(measured_forces.ptr());
    for (const auto& m : measured) {
      nb::object value;
      if (exact_dict) {
        PyObject* item = PyDict_GetItemWithError(measured_forces.ptr(), m.name.ptr());
        if (!item && PyErr_Occurred()) throw nb::python_error();
        value = nb::borrow(item ? item : Py_None);
      } else {
        quiet.enter();
        value = measured_forces.attr("get")(m.name);
      }
      if (value.is_none()) {
        *m.flag = 0.0;
      } else {
        assign(m.force, value.ptr(), quiet);
        *m.flag = 1.0;
      }
    }
  }
};

/// Seconds on the clock of Python's ``time.perf_counter`` (CLOCK_MONOTONIC on Linux, as std::chrono's
/// steady_clock): a ``start`` taken in Python and a time taken here can be subtracted.
double perf_counter() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// The ``wbc.ControlResult`` of an OK tick made here (``run_record``, QPController.compute's fast lane): what
/// ``QPController._result`` makes in Python, the same fields, from a fresh copy of x (``tau``, ``qdd`` and
/// each contact's force are views of it, as on the Python path).  Made with numpy's C API instead of numpy's
/// slicing, and without running the dataclass's Python ``__init__``, which only stores its eight fields (the
/// object is ``object.__new__`` with the fields set as attributes): several times cheaper from here.
/// tests/test_native.py holds the record equal, field by field, to the one the Python path makes.
struct OkRecord {
  struct Span {  // x[start:start + size]
    npy_intp start = 0, size = 0;
  };
  nb::object result_type;  // wbc.controller.ControlResult
  nb::object status_ok;    // wbc.controller.Status.OK
  nb::object message;      // ""
  nb::object path;         // "native"
  nb::object empty;        // () for object.__new__
  Span qdd, tau;
  std::vector<std::pair<nb::object, Span>> forces;  // (contact name, its force in x)
  nb::object fields[8];    // tau, qdd, forces, status, message, iterations, timings, path
  nb::object keys[6];      // the timings' keys: update, assembly, solve, inputs, native_call, total
  const double* x = nullptr;  // the tick's solution buffer
  npy_intp nx = 0;

  bool bound() const { return result_type.is_valid(); }

  static void set_item(const nb::dict& d, const nb::object& key, double value) {
    PyObject* number = PyFloat_FromDouble(value);
    if (!number || PyDict_SetItem(d.ptr(), key.ptr(), number) != 0) {
      Py_XDECREF(number);
      throw nb::python_error();
    }
    Py_DECREF(number);
  }

  /// base[s.start:s.start + s.size], a view (base: a 1-D float64 array)
  static nb::object view(const nb::object& base, const Span& s) {
    double* data = static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(base.ptr()))) + s.start;
    npy_intp size = s.size;
    PyObject* v = PyArray_New(&PyArray_Type, 1, &size, NPY_DOUBLE, nullptr, data, 0, NPY_ARRAY_CARRAY, nullptr);
    if (!v) throw nb::python_error();
    Py_INCREF(base.ptr());
    if (PyArray_SetBaseObject(reinterpret_cast<PyArrayObject*>(v), base.ptr()) != 0) {  // steals base
      Py_DECREF(v);
      throw nb::python_error();
    }
    return nb::steal(v);
  }

  /// The record of the tick whose timings are in ``info`` (TickInfo); ``start``: the ``time.perf_counter()``
  /// at which compute began (its ``total`` time counts from it to the record made, ``native_call`` is that
  /// without the inputs').
  nb::object make(const double* info, double start) const {
    npy_intp n = nx;
    nb::object fresh = nb::steal(PyArray_SimpleNew(1, &n, NPY_DOUBLE));
    if (!fresh.is_valid()) throw nb::python_error();
    std::memcpy(PyArray_DATA(reinterpret_cast<PyArrayObject*>(fresh.ptr())), x,
                static_cast<size_t>(nx) * sizeof(double));
    nb::dict by_contact;
    for (const auto& [name, span] : forces) by_contact[name] = view(fresh, span);
    const double seconds[4] = {info[wbc::INFO_UPDATE], info[wbc::INFO_ASSEMBLY], info[wbc::INFO_SOLVE],
                               info[wbc::INFO_INPUTS]};
    nb::dict timings;
    for (int i = 0; i < 4; ++i) set_item(timings, keys[i], seconds[i]);
    set_item(timings, keys[4], 0.0);  // native_call and total: when the record is made, below
    set_item(timings, keys[5], 0.0);
    const nb::object values[8] = {view(fresh, tau), view(fresh, qdd), by_contact, status_ok, message,
                                  nb::int_(static_cast<long>(info[wbc::INFO_ITERATIONS])), timings, path};
    nb::object out = nb::steal(PyBaseObject_Type.tp_new(reinterpret_cast<PyTypeObject*>(result_type.ptr()),
                                                        empty.ptr(), nullptr));
    if (!out.is_valid()) throw nb::python_error();
    for (int i = 0; i < 8; ++i)
      if (PyObject_SetAttr(out.ptr(), fields[i].ptr(), values[i].ptr()) != 0) throw nb::python_error();
    const double total = perf_counter() - start;
    set_item(timings, keys[4], total - seconds[3]);
    set_item(timings, keys[5], total);
    return out;
  }
};

/// The tick and the Python buffers it reads and writes (kept alive here).
struct PyTick {
  std::unique_ptr<wbc::NativeTick> tick;
  nb::object buffers[8];

  void bind(Array inputs, Array states, Array x, Array M, Array h, Array Jf, Array q_last, Array info) {
    const auto& f = *tick->formulation;
    const size_t nv = static_cast<size_t>(tick->state->nv), nf = static_cast<size_t>(f.layout.nf);
    if (x.size() != static_cast<size_t>(f.nx)) throw std::invalid_argument("x buffer needs nx entries");
    if (M.size() != nv * nv || h.size() != nv || Jf.size() != nf * nv)
      throw std::invalid_argument("M, h, Jf buffers need nv x nv, nv, nf x nv entries");
    if (q_last.size() != static_cast<size_t>(tick->state->nq) || info.size() != wbc::INFO_SIZE)
      throw std::invalid_argument("q_last and info buffers need nq and 5 entries");
    Array arrays[8] = {inputs, states, x, M, h, Jf, q_last, info};
    for (int i = 0; i < 8; ++i) buffers[i] = nb::cast(arrays[i]);
    tick->bind_buffers(inputs.data(), states.data(), x.data(), M.data(), h.data(), Jf.data(), q_last.data(),
                       info.data());
    info_ = info.data();
  }

  InputWriter inputs;

  /// The input sources (wbc/native.py, NativeQP): ``scalars`` (piece, dotted attribute, slot, truth),
  /// ``arrays`` (piece, dotted attribute, view), ``references`` (piece, attribute, tuple of views),
  /// ``measured`` (contact name, force view, flag view); slots index the bound input buffer, views are
  /// C-contiguous float64 views into it.
  void bind_inputs(nb::list scalars, nb::list arrays, nb::list references, nb::list measured, nb::object constant_type,
                   nb::object sampled_type, nb::object assign_parts, nb::object silence, nb::object restore) {
    auto buffer = nb::cast<Array>(buffers[0]);
    double* data = buffer.data();
    const long n = static_cast<long>(buffer.size());
    auto slot = [&](nb::handle i) {
      const long k = nb::cast<long>(i);
      if (k < 0 || k >= n) throw std::invalid_argument("input slot out of the buffer");
      return data + k;
    };
    InputWriter w;
    w.buffer = data;
    auto entry = [](nb::handle item, size_t size) {  // one source: a tuple of ``size`` items
      auto t = nb::cast<nb::tuple>(item);
      if (nb::len(t) != size) throw std::invalid_argument("an input source has the wrong number of items");
      return t;
    };
    auto at = [](const nb::tuple& t, Py_ssize_t i) { return nb::handle(PyTuple_GET_ITEM(t.ptr(), i)); };
    for (auto item : scalars) {
      auto t = entry(item, 4);
      w.scalars.push_back({nb::borrow(at(t, 0)), InputWriter::attribute_path(nb::cast<std::string>(at(t, 1))),
                           slot(at(t, 2)), nb::cast<bool>(at(t, 3))});
    }
    for (auto item : arrays) {
      auto t = entry(item, 3);
      w.arrays.push_back({nb::borrow(at(t, 0)), InputWriter::attribute_path(nb::cast<std::string>(at(t, 1))),
                          Target(at(t, 2)), nb::none()});
    }
    for (auto item : references) {
      auto t = entry(item, 3);
      InputWriter::Reference r{nb::borrow(at(t, 0)), nb::str(nb::cast<std::string>(at(t, 1)).c_str()), {},
                               nb::borrow(at(t, 2)), nb::none()};
      for (auto v : nb::cast<nb::tuple>(at(t, 2))) r.views.emplace_back(v);
      w.references.push_back(std::move(r));
    }
    for (auto item : measured) {
      auto t = entry(item, 3);
      const Target flag(at(t, 2));
      if (flag.size != 1) throw std::invalid_argument("a measured-force flag is one number");
      w.measured.push_back({nb::borrow(at(t, 0)), Target(at(t, 1)), flag.data});
    }
    w.constant_type = constant_type;
    w.sampled_type = sampled_type;
    w.silence = silence;
    w.restore = restore;
    w.assign_parts = assign_parts;
    w.all = nb::steal(PySlice_New(nullptr, nullptr, nullptr));
    inputs = std::move(w);
  }

  /// Write the inputs (t and ``measured``, a mapping of contact names to forces) then run the tick.
  int run_with_inputs(nb::handle q, nb::handle v, double t, nb::handle measured) {
    if (!inputs.buffer) throw std::logic_error("NativeTick: inputs not bound");
    const Float64Buffer qb(q.ptr()), vb(v.ptr());  // refused before any input is read
    const double* q_data = state_vector(qb, tick->state->nq, "q");
    const double* v_data = state_vector(vb, tick->state->nv, "v");
    const double start = perf_counter();
    inputs.write(t, measured);
    info_[wbc::INFO_INPUTS] = perf_counter() - start;
    return tick_at(q_data, v_data, t);
  }

  /// ``run_with_inputs`` for the fast lane of QPController.compute (``run_record``): ``measured`` must be a dict
  /// whose values are all C-contiguous float64 arrays of three finite numbers (what the Python path's
  /// clean_measurements keeps as they are), else TICK_UNUSUAL_MEASUREMENT is returned before anything is
  /// written or run.
  int run_fast(nb::handle q, nb::handle v, double t, nb::handle measured) {
    if (!PyDict_CheckExact(measured.ptr())) return wbc::TICK_UNUSUAL_MEASUREMENT;
    PyObject *key, *value;
    Py_ssize_t pos = 0;
    while (PyDict_Next(measured.ptr(), &pos, &key, &value)) {
      const Float64Buffer b(value);
      if (!(b.is_vector(3) && std::isfinite(b.data()[0]) && std::isfinite(b.data()[1]) && std::isfinite(b.data()[2])))
        return wbc::TICK_UNUSUAL_MEASUREMENT;
    }
    return run_with_inputs(q, v, t, measured);
  }

  double* info_ = nullptr;  // the bound info buffer (TickInfo)

  OkRecord record;
  /// The conditioning check's clock (QPController.singularity_check, which sets both): good ticks until the
  /// next check, and whether the last one found ρ below the tolerance (then every good tick checks).
  int check_countdown = 0;
  bool near_singularity = false;

  /// What ``run_record`` makes an OK tick's ControlResult of: its class, Status.OK, the path's name, the slices
  /// of q̈ and τ in x, and (contact name, slice of its force in x) for each contact.
  void bind_record(nb::object result_type, nb::object status_ok, nb::str path, nb::slice qdd, nb::slice tau,
                   nb::list forces) {
    if (!buffers[2].is_valid()) throw std::logic_error("NativeTick: buffers not bound");
    const npy_intp nx = tick->formulation->nx;
    auto span = [nx](nb::handle slice) {
      Py_ssize_t start, stop, step, length;
      if (PySlice_GetIndicesEx(slice.ptr(), nx, &start, &stop, &step, &length) != 0) throw nb::python_error();
      if (step != 1) throw std::invalid_argument("a read-out slice must have step 1");
      return OkRecord::Span{start, length};
    };
    OkRecord r;
    r.result_type = result_type;
    r.status_ok = status_ok;
    r.message = nb::str("");
    r.path = path;
    r.empty = nb::steal(PyTuple_New(0));
    r.qdd = span(qdd);
    r.tau = span(tau);
    for (auto item : forces) {
      auto pair = nb::cast<nb::tuple>(item);
      if (nb::len(pair) != 2) throw std::invalid_argument("a force read-out is (contact name, slice)");
      r.forces.emplace_back(nb::borrow<nb::str>(pair[0]), span(pair[1]));
    }
    const char* fields[8] = {"tau", "qdd", "forces", "status", "message", "iterations", "timings", "path"};
    for (int i = 0; i < 8; ++i) r.fields[i] = nb::steal(PyUnicode_InternFromString(fields[i]));
    const char* names[6] = {"update", "assembly", "solve", "inputs", "native_call", "total"};
    for (int i = 0; i < 6; ++i) r.keys[i] = nb::steal(PyUnicode_InternFromString(names[i]));
    r.x = nb::cast<Array>(buffers[2]).data();
    r.nx = nx;
    record = std::move(r);
  }

  /// ``run_fast``, and for an OK tick whose conditioning check is not due (see ``check_countdown``, one tick
  /// counted off) its ControlResult (``record``); any other tick: its status code, nothing counted off (the
  /// Python side makes its result and runs the check when it is due).  ``start``: compute's time.perf_counter().
  nb::object run_record(nb::handle q, nb::handle v, double t, nb::handle measured, double start) {
    const int code = run_fast(q, v, t, measured);
    if (code != wbc::TICK_OK || near_singularity || check_countdown <= 1 || !record.bound()) return nb::int_(code);
    --check_countdown;
    return record.make(info_, start);
  }

  int run(nb::handle q, nb::handle v, double t) {
    const Float64Buffer qb(q.ptr()), vb(v.ptr());
    return tick_at(state_vector(qb, tick->state->nq, "q"), state_vector(vb, tick->state->nv, "v"), t);
  }

  int tick_at(const double* q, const double* v, double t) {
    const int nq = tick->state->nq, nv = tick->state->nv;
    return tick->tick(Eigen::Map<const Eigen::VectorXd>(q, nq), Eigen::Map<const Eigen::VectorXd>(v, nv), t);
  }

  nb::dict problem() const {
    const auto& f = *tick->formulation;
    nb::dict d;
    d["H"] = to_numpy(f.H);
    d["g"] = to_numpy(f.g);
    d["A"] = to_numpy(f.A);
    d["b"] = to_numpy(f.b);
    d["C"] = to_numpy(f.solver_C());
    d["l"] = to_numpy(f.solver_l());
    d["u"] = to_numpy(f.solver_u());
    d["A_task"] = to_numpy(f.A_task);
    d["b_task"] = to_numpy(f.b_task);
    d["w_task"] = to_numpy(f.w_task);
    d["Jc"] = to_numpy(f.Jc);
    d["Jf"] = to_numpy(f.Jf);
    d["rc"] = to_numpy(f.rc);
    d["C_x"] = to_numpy(f.C_x);
    d["l_x"] = to_numpy(f.l_x);
    d["u_x"] = to_numpy(f.u_x);
    d["M"] = to_numpy(tick->state->M);
    d["h"] = to_numpy(tick->state->h);
    if (f.eliminate_torques) {
      d["T"] = to_numpy(f.T);
      d["t0"] = to_numpy(f.t0);
    }
    return d;
  }
};

/// The garbage collector's view of a NativeTick: it holds the Python pieces (their attributes are its
/// inputs), and a piece may hold what holds the tick (a reference closing over the controller): without
/// these the cycle would never be freed.
int pytick_traverse(PyObject* self, visitproc visit, void* arg) {
  if (!nb::inst_ready(self)) return 0;
  const PyTick* t = nb::inst_ptr<PyTick>(self);
  for (const auto& b : t->buffers) Py_VISIT(b.ptr());
  const InputWriter& w = t->inputs;
  for (const auto& s : w.scalars) Py_VISIT(s.piece.ptr());
  for (const auto& a : w.arrays) {
    Py_VISIT(a.piece.ptr());
    Py_VISIT(a.target.view.ptr());
    Py_VISIT(a.last.ptr());
  }
  for (const auto& r : w.references) {
    Py_VISIT(r.piece.ptr());
    Py_VISIT(r.views_tuple.ptr());
    Py_VISIT(r.written.ptr());
    Py_VISIT(r.sampled.ref.ptr());
    Py_VISIT(r.sampled.tables.ptr());
    for (const auto& v : r.views) Py_VISIT(v.view.ptr());
  }
  for (const auto& m : w.measured) Py_VISIT(m.force.view.ptr());
  const OkRecord& r = t->record;
  for (const nb::object* o : {&r.result_type, &r.status_ok, &r.message, &r.path}) Py_VISIT(o->ptr());
  Py_VISIT(w.constant_type.ptr());
  Py_VISIT(w.sampled_type.ptr());
  Py_VISIT(w.silence.ptr());
  Py_VISIT(w.restore.ptr());
  Py_VISIT(w.assign_parts.ptr());
  Py_VISIT(Py_TYPE(self));
  return 0;
}

int pytick_clear(PyObject* self) {
  if (!nb::inst_ready(self)) return 0;
  PyTick* t = nb::inst_ptr<PyTick>(self);
  t->inputs = InputWriter();  // unbound: a later ``run`` raises instead of reading freed objects
  t->record = OkRecord();    // unbound: run_record returns status codes only
  return 0;
}

PyType_Slot pytick_slots[] = {{Py_tp_traverse, reinterpret_cast<void*>(pytick_traverse)},
                              {Py_tp_clear, reinterpret_cast<void*>(pytick_clear)},
                              {0, nullptr}};

/// A native back end called on a whole problem (the Python path's use of eiquadprog).
struct PySolver {
  std::unique_ptr<wbc::Solver> solver;

  nb::tuple solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                  const Eigen::VectorXd& b, const Eigen::MatrixXd& C, const Eigen::VectorXd& l,
                  const Eigen::VectorXd& u, bool C_unchanged) {
    const wbc::SolveResult r = solver->solve(H, g, A, b, C, l, u, C_unchanged);
    return nb::make_tuple(r.ok, r.status, r.iterations, to_numpy(solver->x()));
  }
};

}  // namespace

NB_MODULE(_native, m) {
  if (_import_array() < 0) throw nb::python_error();  // numpy's C API (OkRecord)
  m.doc() = "wbc's compiled tick: pinocchio pass, QP assembly, solve and read-out in one call (see wbc/native.py)";

  m.def("kinds", &wbc::Registry::kinds, "The Python class names of the pieces the native tick builds.");

  nb::class_<PyTick>(m, "NativeTick", nb::type_slots(pytick_slots))
      .def(
          "__init__",
          [](PyTick* self, nb::bytes model, nb::list tasks, nb::list contacts, nb::list constraints,
             double regularization, bool eliminate_torques, const std::string& solver, nb::dict settings, double dt,
             int weights_offset, int active_offset) {
            new (self) PyTick();
            self->tick = std::make_unique<wbc::NativeTick>(
                std::string(model.c_str(), model.size()), to_params(tasks), to_params(contacts),
                to_params(constraints), regularization, eliminate_torques, solver, to_settings(settings), dt,
                weights_offset, active_offset);
          },
          "model"_a, "tasks"_a, "contacts"_a, "constraints"_a, "regularization"_a, "eliminate_torques"_a, "solver"_a,
          "settings"_a, "dt"_a, "weights_offset"_a, "active_offset"_a)
      .def("bind_buffers", &PyTick::bind, "inputs"_a.noconvert(), "states"_a.noconvert(), "x"_a.noconvert(),
           "M"_a.noconvert(), "h"_a.noconvert(), "Jf"_a.noconvert(), "q_last"_a.noconvert(), "info"_a.noconvert(),
           "Bind the buffers every tick reads (inputs, states) and writes (x, M, h, Jf, q_last: the last finite q, "
           "info: update, assembly and solve seconds, the iterations, the seconds ``run`` spent writing the "
           "inputs); kept alive here.")
      .def("bind_inputs", &PyTick::bind_inputs, "scalars"_a, "arrays"_a, "references"_a, "measured"_a,
           "constant_type"_a, "sampled_type"_a, "assign_parts"_a, "silence"_a, "restore"_a,
           "The sources of the per-tick inputs, read from the Python pieces by ``run`` (wbc/native.py).")
      .def("run", &PyTick::run_with_inputs, "q"_a, "v"_a, "t"_a, "measured"_a,
           "Write the inputs (bind_inputs) at time t (s) with the measured forces, then tick (see ``tick``).")
      .def("bind_record", &PyTick::bind_record, "result_type"_a, "status_ok"_a, "path"_a, "qdd"_a, "tau"_a,
           "forces"_a, "What run_record makes an OK tick's ControlResult of (wbc/native.py, NativeQP).")
      .def("run_record", &PyTick::run_record, "q"_a, "v"_a, "t"_a, "measured"_a, "start"_a,
           "``run`` when ``measured`` is a dict of C-contiguous float64 3-vectors of finite numbers, else status 6 "
           "(nothing written or run); for an OK tick whose conditioning check is not due, its ControlResult (one "
           "tick counted off check_countdown; start: compute's time.perf_counter()), else the status code: "
           "QPController.compute's fast lane.")
      .def_rw("check_countdown", &PyTick::check_countdown,
              "Good ticks until the next conditioning check (QPController.singularity_check).")
      .def_rw("near_singularity", &PyTick::near_singularity,
              "Whether the last conditioning check found rho below the tolerance (then every good tick checks).")
      .def("tick", &PyTick::run, "q"_a, "v"_a, "t"_a,
           "One tick at (q, v) and time t (s): returns the status code (0 ok, 1 invalid weight, 2 non-finite "
           "reference, 3 solver failed, 4 non-finite solution, 5 non-finite q or v or t: nothing run); x is "
           "written into the bound buffer.")
      .def("conditioning", [](const PyTick& t, double weight_ratio, double structural_rank) {
        return t.tick->conditioning(weight_ratio, structural_rank);
      }, "weight_ratio"_a, "structural_rank"_a,
           "rho = sigma_r / sigma_max of the last tick's primary rows, r their design rank "
           "(QPController.conditioning's ratio; wbc/conditioning.py); -1 when no design rank was given for them.")
      .def("primary_pieces", [](const PyTick& t, double weight_ratio) { return t.tick->primary_pieces(weight_ratio); },
           "weight_ratio"_a, "The primary pieces of the last tick (contact i as i, task j as n_contacts + j).")
      .def("set_design_rank", [](PyTick& t, const std::vector<int>& pieces, int rank) {
        t.tick->set_design_rank(pieces, rank);
      }, "pieces"_a, "rank"_a, "Keep the design rank (-1: unknown) of the rows of these primary pieces.")
      .def_prop_ro("conditioning_method", [](const PyTick& t) { return t.tick->conditioning_method(); },
                   "How the last conditioning ratio was decided: 0 not at all (no rows, no design rank), 1 the Gram "
                   "matrix, 2 the SVD (native/src/tick.hpp).")
      .def("reset", [](PyTick& t) { t.tick->reset(); }, "Cold solver start and integrators at zero.")
      .def_prop_ro("timings", [](const PyTick& t) {
        auto a = t.tick->timings();
        return nb::make_tuple(a[0], a[1], a[2]);
      }, "Seconds of the last tick's pinocchio pass, assembly and solve.")
      .def_prop_ro("iterations", [](const PyTick& t) { return t.tick->iterations(); })
      .def_prop_ro("solver_status", [](const PyTick& t) { return t.tick->solver_status(); })
      .def_prop_ro("solver_name", [](const PyTick& t) { return t.tick->solver_name(); })
      .def_prop_ro("nx", [](const PyTick& t) { return t.tick->formulation->nx; })
      .def_prop_ro("n", [](const PyTick& t) { return t.tick->formulation->n; })
      .def("problem", &PyTick::problem, "Copies of the last tick's rows and solver problem (for the fallbacks).");

  nb::class_<PySolver>(m, "Solver")
      .def(
          "__init__", [](PySolver* self, const std::string& name) { new (self) PySolver{wbc::make_solver(name)}; },
          "name"_a, "A back end by name (proxsuite with wbc.solvers' default settings, or eiquadprog).")
      .def("solve", &PySolver::solve, "H"_a, "g"_a, "A"_a, "b"_a, "C"_a, "l"_a, "u"_a, "C_unchanged"_a = false,
           "minimise ½ xᵀHx + gᵀx s.t. Ax = b, l ≤ Cx ≤ u: returns (ok, status, iterations, x).")
      .def("reset", [](PySolver& s) { s.solver->reset(); })
      .def_prop_ro("name", [](const PySolver& s) { return s.solver->name(); });
}
