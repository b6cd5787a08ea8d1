#include "latency.hpp"

#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include <cmath>
#include <vector>

#include "kernels.hpp"
#include "tree.hpp"

namespace nb = nanobind;

namespace {

// The data of a float64 array of `size` entries in the layout the core takes, or null.
double* f64(PyObject* o, npy_intp size, bool write) {
  if (!PyArray_CheckExact(o)) return nullptr;
  auto* a = reinterpret_cast<PyArrayObject*>(o);
  if (PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_ISCARRAY_RO(a) || !PyArray_ISNOTSWAPPED(a) || PyArray_SIZE(a) != size)
    return nullptr;
  if (write && !PyArray_ISWRITEABLE(a)) return nullptr;
  return static_cast<double*>(PyArray_DATA(a));
}

PyObject* new_array(npy_intp rows, npy_intp cols) {
  npy_intp dims[2] = {rows, cols};
  return PyArray_SimpleNew(2, dims, NPY_DOUBLE);
}

// (q, P) -> T (4, 4) or None; with jacobian, J (6, dof) or None.
PyObject* one(PyObject* const* args, Py_ssize_t nargs, bool jacobian) {
  if (nargs != 2) {
    PyErr_SetString(PyExc_TypeError, "expected (q, P)");
    return nullptr;
  }
  PyObject* Po = args[1];
  if (!PyArray_CheckExact(Po) || PyArray_SIZE(reinterpret_cast<PyArrayObject*>(Po)) < 14) Py_RETURN_NONE;
  const double* P = f64(Po, PyArray_SIZE(reinterpret_cast<PyArrayObject*>(Po)), false);
  if (P == nullptr) Py_RETURN_NONE;
  const npy_intp dof = static_cast<npy_intp>(P[1]);
  const double* q = f64(args[0], dof, false);
  if (q == nullptr || PyArray_NDIM(reinterpret_cast<PyArrayObject*>(args[0])) != 1) Py_RETURN_NONE;
  if (jacobian) {  // the pose is scratch here
    PyObject* J = new_array(6, dof);
    if (J == nullptr) return nullptr;
    double T[16];
    if (!fk::base::chain_one(q, dof, P, T, static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(J))))) {
      Py_DECREF(J);
      Py_RETURN_NONE;
    }
    return J;
  }
  PyObject* T = new_array(4, 4);
  if (T == nullptr) return nullptr;
  if (!fk::base::chain_one(q, dof, P, static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(T))), nullptr)) {
    Py_DECREF(T);
    Py_RETURN_NONE;
  }
  return T;
}

// One side of a path for buffer_lookup_one: a tuple of edges, each a float64 array of 7 values
// (a static edge) or a tuple (stamps (n,), rows (n, 7)) (a dynamic one). False if it is not so.
bool edge_views(PyObject* side, std::vector<fk::EdgeView>& out) {
  if (!PyTuple_Check(side)) return false;
  const Py_ssize_t n = PyTuple_GET_SIZE(side);
  out.resize(n);
  for (Py_ssize_t k = 0; k < n; ++k) {
    PyObject* e = PyTuple_GET_ITEM(side, k);
    if (PyTuple_Check(e) && PyTuple_GET_SIZE(e) == 2) {
      PyObject *so = PyTuple_GET_ITEM(e, 0), *ro = PyTuple_GET_ITEM(e, 1);
      if (!PyArray_CheckExact(so)) return false;
      const npy_intp m = PyArray_SIZE(reinterpret_cast<PyArrayObject*>(so));
      const double* st = f64(so, m, false);
      const double* rows = f64(ro, 7 * m, false);
      if (st == nullptr || rows == nullptr) return false;
      out[k] = fk::EdgeView{nullptr, st, rows, static_cast<int64_t>(m)};
    } else {
      const double* pose = f64(e, 7, false);
      if (pose == nullptr) return false;
      out[k] = fk::EdgeView{pose, nullptr, nullptr, 0};
    }
  }
  return true;
}

// (t, src, tgt) -> T_target_source (4, 4), or None (an edge without data at t, or arguments not
// as described at edge_views: the caller's Python path then answers or words the error).
PyObject* buffer_lookup_one(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 3) {
    PyErr_SetString(PyExc_TypeError, "expected (t, src, tgt)");
    return nullptr;
  }
  const double t = PyFloat_AsDouble(args[0]);
  if (t == -1.0 && PyErr_Occurred()) return nullptr;
  thread_local std::vector<fk::EdgeView> src, tgt;
  if (!edge_views(args[1], src) || !edge_views(args[2], tgt)) Py_RETURN_NONE;
  PyObject* T = new_array(4, 4);
  if (T == nullptr) return nullptr;
  double* Td = static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(T)));
  if (!fk::buffer_lookup_one(src.data(), static_cast<int64_t>(src.size()), tgt.data(),
                             static_cast<int64_t>(tgt.size()), t, Td)) {
    Py_DECREF(T);
    Py_RETURN_NONE;
  }
  return T;
}

// (rows, T, tol) -> (Q (8, 6), V (8,) bool, any valid) for one pose T (4, 4) of a nominal UR arm
// (rows its DH table (6, 4)), or None when T is not a finite float64 4x4 as the core takes it.
PyObject* ur_ik_one(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 3) {
    PyErr_SetString(PyExc_TypeError, "expected (rows, T, tol)");
    return nullptr;
  }
  const double* rows = f64(args[0], 24, false);
  const double* T = f64(args[1], 16, false);
  const double tol = PyFloat_AsDouble(args[2]);
  if (tol == -1.0 && PyErr_Occurred()) return nullptr;
  if (rows == nullptr || T == nullptr) Py_RETURN_NONE;
  for (int k = 0; k < 16; ++k)
    if (!std::isfinite(T[k])) Py_RETURN_NONE;
  PyObject* Q = new_array(8, 6);
  npy_intp dims[1] = {8};
  PyObject* V = PyArray_SimpleNew(1, dims, NPY_BOOL);
  if (Q == nullptr || V == nullptr) {
    Py_XDECREF(Q);
    Py_XDECREF(V);
    return nullptr;
  }
  const double zero = 0.0;
  bool* v = static_cast<bool*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(V)));
  fk::base::ur_ik_serial(rows, T, &zero, 1, tol, static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(Q))),
                         v);
  bool any = false;
  for (int k = 0; k < 8; ++k) any = any || v[k];
  return Py_BuildValue("(NNO)", Q, V, any ? Py_True : Py_False);
}

PyObject* fk_one(PyObject*, PyObject* const* args, Py_ssize_t nargs) { return one(args, nargs, false); }
PyObject* jac_one(PyObject*, PyObject* const* args, Py_ssize_t nargs) { return one(args, nargs, true); }

PyMethodDef methods[] = {
    {"fk_one", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(fk_one)), METH_FASTCALL,
     "fk_one(q, P): the pose (4, 4) of one configuration of the packed chain P, or None (q not as the core "
     "takes it, or holding NaN or infinity)."},
    {"jac_one", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(jac_one)), METH_FASTCALL,
     "jac_one(q, P): the geometric Jacobian (6, dof) of one configuration, or None (as fk_one)."},
    {"buffer_lookup_one", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(buffer_lookup_one)),
     METH_FASTCALL,
     "buffer_lookup_one(t, src, tgt): T_target_source (4, 4) at time t from the edges up from the source and "
     "from the target (bottom first), or None where an edge has no data at t."},
    {"ur_ik_one", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(ur_ik_one)), METH_FASTCALL,
     "ur_ik_one(rows, T, tol): (Q (8, 6), V (8,), any valid) for one pose of a nominal UR arm, or None."},
    {nullptr, nullptr, 0, nullptr}};

int init_numpy() {
  import_array1(-1);
  return 0;
}

}  // namespace

namespace fk {

void bind_latency(nb::module_& m) {
  if (init_numpy() < 0) throw nb::python_error();
  for (PyMethodDef* d = methods; d->ml_name != nullptr; ++d) {
    PyObject* f = PyCFunction_NewEx(d, nullptr, m.attr("__name__").ptr());
    if (f == nullptr || PyModule_AddObject(m.ptr(), d->ml_name, f) < 0) throw nb::python_error();
  }
}

}  // namespace fk
