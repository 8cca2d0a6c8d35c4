#include "port_access.hpp"

#include <Python.h>

#include <cstring>
#include <string>

namespace bbpy {

namespace {

// One port: where its values are, and how it may be used by attribute.
struct PortSlot {
  PyObject* name;           // interned, so `u.phi` usually matches by pointer
  PyObject* array;          // the value it was made from: keeps `data` alive even if
                            // dict.__setitem__(u, ...) swaps the dict's entry behind our back
  double* data;             // the engine's buffer
  Py_ssize_t width;
  bool writeable;
  PyObject* read_view;      // what `u.wide` returns: a read-only view (wide ports only)
};

struct PortsObject {
  PyDictObject dict;  // a real dict underneath: u["phi"], keys(), items(), len() as before
  PortSlot* slots;
  Py_ssize_t count;
};

PortsObject* as_ports(PyObject* self) { return reinterpret_cast<PortsObject*>(self); }

void clear_slots(PortsObject* p) {
  for (Py_ssize_t i = 0; i < p->count; ++i) {
    Py_XDECREF(p->slots[i].name);
    Py_XDECREF(p->slots[i].array);
    Py_XDECREF(p->slots[i].read_view);
  }
  PyMem_Free(p->slots);
  p->slots = nullptr;
  p->count = 0;
}

std::string port_list(PortsObject* p) {
  std::string out;
  for (Py_ssize_t i = 0; i < p->count; ++i) {
    if (i > 0) out += ", ";
    out += PyUnicode_AsUTF8(p->slots[i].name);
  }
  return out.empty() ? "none" : out;
}

// A float64, 1-D, contiguous buffer?  Fills `view` (the caller releases it).
bool float64_vector(Py_buffer& view) {
  const char* f = view.format != nullptr ? view.format : "B";
  const bool is_double = std::strcmp(f, "d") == 0 || std::strcmp(f, "<d") == 0 || std::strcmp(f, "=d") == 0;
  return is_double && view.ndim == 1 && view.itemsize == 8 &&
         (view.strides == nullptr || view.strides[0] == 8);
}

// What `u.wide` returns for a writeable wide port: the same memory, read-only.
PyObject* read_only_view(PyObject* array) {
  PyObject* view = PyObject_CallMethod(array, "view", nullptr);
  if (view != nullptr) {
    PyObject* flags = PyObject_GetAttrString(view, "flags");
    const int rc = flags != nullptr ? PyObject_SetAttrString(flags, "writeable", Py_False) : -1;
    Py_XDECREF(flags);
    if (rc == 0) return view;
    Py_DECREF(view);
    return nullptr;
  }
  PyErr_Clear();  // not a numpy array: a read-only memoryview of it
  PyObject* mv = PyMemoryView_FromObject(array);
  if (mv == nullptr) return nullptr;
  PyObject* ro = PyObject_CallMethod(mv, "toreadonly", nullptr);
  Py_DECREF(mv);
  return ro;
}

// Records where each value's buffer is; every value must be a 1-D float64 array.
int build_slots(PortsObject* p) {
  clear_slots(p);
  const Py_ssize_t n = PyDict_Size(reinterpret_cast<PyObject*>(p));
  p->slots = static_cast<PortSlot*>(PyMem_Calloc(static_cast<std::size_t>(n > 0 ? n : 1), sizeof(PortSlot)));
  if (p->slots == nullptr) {
    PyErr_NoMemory();
    return -1;
  }
  Py_ssize_t pos = 0;
  PyObject *key = nullptr, *value = nullptr;
  while (PyDict_Next(reinterpret_cast<PyObject*>(p), &pos, &key, &value)) {
    if (!PyUnicode_Check(key)) {
      PyErr_Format(PyExc_TypeError, "port names must be strings, got %R", key);
      return -1;
    }
    Py_buffer view;
    const bool has_buffer = PyObject_GetBuffer(value, &view, PyBUF_FULL_RO) == 0;
    if (!has_buffer || !float64_vector(view)) {
      if (has_buffer) PyBuffer_Release(&view);
      PyErr_Clear();
      PyErr_Format(PyExc_TypeError, "port %R: expected a 1-D contiguous float64 array, got %.100s", key,
                   Py_TYPE(value)->tp_name);
      return -1;
    }
    PortSlot& s = p->slots[p->count++];
    Py_INCREF(key);
    s.name = key;
    PyUnicode_InternInPlace(&s.name);
    Py_INCREF(value);
    s.array = value;
    s.data = static_cast<double*>(view.buf);
    s.width = view.shape != nullptr ? view.shape[0] : view.len / 8;
    s.writeable = view.readonly == 0;
    PyBuffer_Release(&view);
    if (s.width != 1) {
      if (s.writeable) {
        s.read_view = read_only_view(value);
        if (s.read_view == nullptr) return -1;
      } else {
        Py_INCREF(value);
        s.read_view = value;
      }
    }
  }
  return 0;
}

PortSlot* find_slot(PortsObject* p, PyObject* name) {
  for (Py_ssize_t i = 0; i < p->count; ++i) {
    if (p->slots[i].name == name) return &p->slots[i];
  }
  if (!PyUnicode_Check(name)) return nullptr;
  for (Py_ssize_t i = 0; i < p->count; ++i) {
    if (PyUnicode_Compare(p->slots[i].name, name) == 0) return &p->slots[i];
  }
  return nullptr;
}

// A float (numpy.float64 included) or an integer, not bool (True is not a force); else a TypeError.
bool scalar_of(PyObject* value, const PortSlot& s, double& out) {
  if (PyFloat_Check(value)) {
    out = PyFloat_AS_DOUBLE(value);
    return true;
  }
  // int and numpy integers (an array also has __index__, but is a sequence)
  if (PyIndex_Check(value) && !PyBool_Check(value) && !PySequence_Check(value)) {
    PyObject* integer = PyNumber_Index(value);
    if (integer == nullptr) return false;
    out = PyLong_AsDouble(integer);
    Py_DECREF(integer);
    return !(out == -1.0 && PyErr_Occurred() != nullptr);
  }
  PyErr_Format(PyExc_TypeError, "port '%U' takes a float, got %.100s %.60R (convert with float(...))", s.name,
               Py_TYPE(value)->tp_name, value);
  return false;
}

int assign_wide(const PortSlot& s, PyObject* value) {
  if (PyFloat_Check(value) || (PyIndex_Check(value) && !PySequence_Check(value))) {
    PyErr_Format(PyExc_TypeError,
                 "port '%U' has width %zd: assign a sequence of %zd floats, not a scalar "
                 "(or write one element: y['%U'][i] = value)",
                 s.name, s.width, s.width, s.name);
    return -1;
  }
  if (PyObject_CheckBuffer(value)) {
    Py_buffer view;
    if (PyObject_GetBuffer(value, &view, PyBUF_FULL_RO) == 0) {
      if (float64_vector(view)) {
        const Py_ssize_t n = view.len / 8;
        if (n == s.width) std::memcpy(s.data, view.buf, static_cast<std::size_t>(n) * sizeof(double));
        PyBuffer_Release(&view);
        if (n == s.width) return 0;
        PyErr_Format(PyExc_ValueError, "port '%U' has width %zd, got %zd values", s.name, s.width, n);
        return -1;
      }
      PyBuffer_Release(&view);
    } else {
      PyErr_Clear();
    }
  }
  PyObject* seq = PySequence_Check(value) ? PySequence_Fast(value, "") : nullptr;
  if (seq == nullptr) {
    PyErr_Clear();
    PyErr_Format(PyExc_TypeError, "port '%U' has width %zd: assign a sequence of %zd floats, got %.100s", s.name,
                 s.width, s.width, Py_TYPE(value)->tp_name);
    return -1;
  }
  const Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
  if (n != s.width) {
    Py_DECREF(seq);
    PyErr_Format(PyExc_ValueError, "port '%U' has width %zd, got %zd values", s.name, s.width, n);
    return -1;
  }
  // Every value is checked before any is stored: a bad write leaves the port as it was.
  PyObject** items = PySequence_Fast_ITEMS(seq);
  double value_i = 0.0;
  bool ok = true;
  for (Py_ssize_t i = 0; i < n && ok; ++i) ok = scalar_of(items[i], s, value_i);
  for (Py_ssize_t i = 0; i < n && ok; ++i) scalar_of(items[i], s, s.data[i]);
  Py_DECREF(seq);
  return ok ? 0 : -1;
}

PyObject* ports_getattro(PyObject* self, PyObject* name) {
  PortsObject* p = as_ports(self);
  if (PortSlot* s = find_slot(p, name)) {
    if (s->width == 1) return PyFloat_FromDouble(s->data[0]);
    Py_INCREF(s->read_view);
    return s->read_view;
  }
  PyObject* attr = PyObject_GenericGetAttr(self, name);  // dict methods: keys(), items(), ...
  if (attr != nullptr || !PyErr_ExceptionMatches(PyExc_AttributeError)) return attr;
  PyErr_Clear();
  PyErr_Format(PyExc_AttributeError, "no port named %R (the ports: %s)", name, port_list(p).c_str());
  return nullptr;
}

int ports_setattro(PyObject* self, PyObject* name, PyObject* value) {
  PortsObject* p = as_ports(self);
  PortSlot* s = find_slot(p, name);
  if (s == nullptr) {
    PyErr_Format(PyExc_AttributeError, "no port named %R to assign (the ports: %s)", name, port_list(p).c_str());
    return -1;
  }
  if (value == nullptr) {
    PyErr_Format(PyExc_TypeError, "port '%U' cannot be deleted", s->name);
    return -1;
  }
  if (!s->writeable) {
    PyErr_Format(PyExc_TypeError, "port '%U' is read-only (an input); blocks write only their outputs", s->name);
    return -1;
  }
  if (s->width != 1) return assign_wide(*s, value);
  return scalar_of(value, *s, s->data[0]) ? 0 : -1;
}

PyObject* fixed(PyObject* key) {
  PyErr_Format(PyExc_TypeError,
               "port views are fixed: write into the array (y[%R][0] = value, or y[%R][:] = values, or "
               "by attribute, y.port = value) instead of assigning to y[%R]",
               key, key, key);
  return nullptr;
}

int ports_ass_subscript(PyObject* /*self*/, PyObject* key, PyObject* /*value*/) {
  fixed(key);
  return -1;
}

PyObject* ports_fixed_method(PyObject* /*self*/, PyObject* /*args*/, PyObject* /*kwds*/) {
  PyObject* key = PyUnicode_FromString("...");
  fixed(key);
  Py_XDECREF(key);
  return nullptr;
}

PyObject* ports_inplace_or(PyObject* /*self*/, PyObject* /*other*/) {
  return ports_fixed_method(nullptr, nullptr, nullptr);
}

int ports_init(PyObject* self, PyObject* args, PyObject* kwds) {
  if (PyDict_Type.tp_init(self, args, kwds) != 0) return -1;
  return build_slots(as_ports(self));
}

int ports_traverse(PyObject* self, visitproc visit, void* arg) {
  Py_VISIT(Py_TYPE(self));
  return PyDict_Type.tp_traverse(self, visit, arg);  // the views; our names and read views hold no cycles
}

void ports_dealloc(PyObject* self) {
  PyTypeObject* type = Py_TYPE(self);
  clear_slots(as_ports(self));
  PyDict_Type.tp_dealloc(self);
  Py_DECREF(type);  // a heap type: each instance holds a reference
}

// dict's mutators, which bypass mp_ass_subscript, each refuse the same way.
PyCFunction fixed_method() { return reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(ports_fixed_method)); }
constexpr int kAnyArgs = METH_VARARGS | METH_KEYWORDS;
PyMethodDef ports_methods[] = {
    {"update", fixed_method(), kAnyArgs, "Not allowed: port views are fixed."},
    {"pop", fixed_method(), kAnyArgs, "Not allowed: port views are fixed."},
    {"popitem", fixed_method(), kAnyArgs, "Not allowed: port views are fixed."},
    {"clear", fixed_method(), kAnyArgs, "Not allowed: port views are fixed."},
    {"setdefault", fixed_method(), kAnyArgs, "Not allowed: port views are fixed."},
    {nullptr, nullptr, 0, nullptr}};

constexpr const char* kDoc =
    "Ports(mapping): port name -> float64 numpy view of the engine's buffer for that port.\n\n"
    "A dict (u['phi'] is the view; inputs are read-only) that is also read and written by\n"
    "attribute: u.phi is a width-1 port as a float, y.force = value stores a float, a wide port\n"
    "by attribute is a read-only view, and y.wide = values copies a sequence of its width in.\n"
    "The views are the buffers themselves, so rebinding a key is an error.";

}  // namespace

void bind_port_access(pybind11::module_& m) {
  // A heap type from a spec: every slot not named here is dict's.
  PyType_Slot slots[] = {
      {Py_tp_doc, const_cast<char*>(kDoc)},
      {Py_tp_init, reinterpret_cast<void*>(ports_init)},
      {Py_tp_dealloc, reinterpret_cast<void*>(ports_dealloc)},
      {Py_tp_traverse, reinterpret_cast<void*>(ports_traverse)},
      {Py_tp_clear, reinterpret_cast<void*>(PyDict_Type.tp_clear)},
      {Py_tp_getattro, reinterpret_cast<void*>(ports_getattro)},
      {Py_tp_setattro, reinterpret_cast<void*>(ports_setattro)},
      {Py_mp_ass_subscript, reinterpret_cast<void*>(ports_ass_subscript)},
      {Py_nb_inplace_or, reinterpret_cast<void*>(ports_inplace_or)},
      {Py_tp_methods, ports_methods},
      {0, nullptr}};
  PyType_Spec spec = {"blockbridge._core.Ports", static_cast<int>(sizeof(PortsObject)), 0,
                      Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC, slots};
  PyObject* bases = PyTuple_Pack(1, reinterpret_cast<PyObject*>(&PyDict_Type));
  if (bases == nullptr) throw pybind11::error_already_set();
  PyObject* type = PyType_FromSpecWithBases(&spec, bases);
  Py_DECREF(bases);
  if (type == nullptr) throw pybind11::error_already_set();
  m.add_object("Ports", pybind11::reinterpret_steal<pybind11::object>(type));
}

}  // namespace bbpy
