"""The C of the native functions' ``out=`` check (docs/architecture.md#interface).

One template of :mod:`.extension_templates`' shared header ``hc_extension.h``: the shape of
each output, the typed error, and the check a call with ``out=`` runs once (dtype, shape,
layout, writeable, no output overlapping another output or an input).
"""

from __future__ import annotations

__all__ = ["OUT"]

OUT = r"""
/* The shape of one output as the call without out= returns it (a matrix in Fortran order). */
typedef struct {
  int ndim;
  npy_intp rows, cols;
} hc_port;

/* Lowest and one-past-highest byte an array can touch. */
static void hc_extent(PyArrayObject *array, const char **low, const char **high) {
  const char *first = PyArray_BYTES(array), *last = first;
  int d;
  for (d = 0; d < PyArray_NDIM(array); ++d) {
    npy_intp n = PyArray_DIM(array, d), stride = PyArray_STRIDE(array, d);
    if (n == 0) {
      *low = *high = first;
      return;
    }
    if (stride < 0) first += stride * (n - 1); else last += stride * (n - 1);
  }
  *low = first;
  *high = last + PyArray_ITEMSIZE(array);
}

/* Bytes of a checked (contiguous float64) output array. */
static npy_intp hc_port_bytes(const hc_port *port) {
  return (npy_intp)sizeof(double) * (port->ndim == 0 ? 1 : port->rows * port->cols);
}

/* Raise OutputArrayError (through _support.out_error); always -1. */
static int hc_out_fail(const char *function, const char *problem, Py_ssize_t index,
                       PyObject *value, const hc_port *ports, Py_ssize_t count,
                       const char *detail) {
  PyObject *shapes = PyTuple_New(count), *result;
  Py_ssize_t i;
  if (shapes == NULL) return -1;
  for (i = 0; i < count; ++i) {
    PyObject *shape = hc_shape(ports[i].ndim, ports[i].rows, ports[i].cols);
    if (shape == NULL) {
      Py_DECREF(shapes);
      return -1;
    }
    PyTuple_SET_ITEM(shapes, i, shape);
  }
  result = PyObject_CallFunction(hc_out_error, "ssnOOs", function, problem, index, value, shapes,
                                 detail);
  Py_DECREF(shapes);
  if (result != NULL) {
    Py_DECREF(result);
    PyErr_Format(PyExc_RuntimeError, "%s: out_error raised nothing", function);
  }
  return -1;
}

/* Check the out= of a call once: a tuple of one writeable, aligned, native float64 array per
 * output (or the array itself for one output) of the shape and layout the call returns, none
 * overlapping an input array or another output. Fills `arrays`; -1 with the typed error.
 * The pairwise tests run only where a cheaper one cannot decide: outputs that follow each
 * other in memory (each from the previous one's end on) are disjoint, and an input clear of
 * the outputs' hull overlaps none of them. */
static int hc_out(PyObject *out, const char *function, const hc_port *ports, Py_ssize_t count,
                  PyObject *const *inputs, const char *const *names, Py_ssize_t inputs_count,
                  PyArrayObject **arrays) {
  Py_ssize_t i, j;
  const char *low, *high, *previous = NULL, *first = NULL, *last = NULL;
  int ordered = 1;
  char detail[32];
  if (count == 1 && PyArray_Check(out)) {
    arrays[0] = (PyArrayObject *)out;
  } else if (PyTuple_Check(out) && PyTuple_GET_SIZE(out) == count) {
    for (i = 0; i < count; ++i) {
      PyObject *item = PyTuple_GET_ITEM(out, i);
      if (!PyArray_Check(item)) return hc_out_fail(function, "array", i, item, ports, count, "");
      arrays[i] = (PyArrayObject *)item;
    }
  } else {
    return hc_out_fail(function, "count", -1, out, ports, count, "");
  }
  for (i = 0; i < count; ++i) {
    PyArrayObject *array = arrays[i];
    const hc_port *port = ports + i;
    const char *problem = NULL;
    if (PyArray_TYPE(array) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(array)) problem = "dtype";
    else if (PyArray_NDIM(array) != port->ndim
             || (port->ndim >= 1 && PyArray_DIM(array, 0) != port->rows)
             || (port->ndim == 2 && PyArray_DIM(array, 1) != port->cols)) problem = "shape";
    else if (!PyArray_ISALIGNED(array) || !(port->ndim == 2 ? PyArray_IS_F_CONTIGUOUS(array)
                                                           : PyArray_IS_C_CONTIGUOUS(array)))
      problem = "layout";
    else if (!PyArray_ISWRITEABLE(array)) problem = "readonly";
    if (problem != NULL)
      return hc_out_fail(function, problem, i, (PyObject *)array, ports, count, "");
    low = PyArray_BYTES(array);
    high = low + hc_port_bytes(port);
    if (i > 0 && !(ordered && low >= previous)) {
      ordered = 0;
      for (j = 0; j < i; ++j) {
        const char *other = PyArray_BYTES(arrays[j]);
        if (low < other + hc_port_bytes(ports + j) && other < high) {
          snprintf(detail, sizeof detail, "out[%zd]", j);
          return hc_out_fail(function, "overlap", i, (PyObject *)array, ports, count, detail);
        }
      }
    }
    previous = high;
    if (i == 0 || low < first) first = low;
    if (i == 0 || high > last) last = high;
  }
  /* Each input's extent once, against every output's (contiguous, checked above). */
  for (j = 0; j < inputs_count; ++j) {
    if (!PyArray_Check(inputs[j])) continue;
    hc_extent((PyArrayObject *)inputs[j], &low, &high);
    if (high <= first || last <= low) continue; /* clear of the outputs' hull */
    for (i = 0; i < count; ++i) {
      const char *data = PyArray_BYTES(arrays[i]);
      if (data < high && low < data + hc_port_bytes(ports + i))
        return hc_out_fail(function, "alias", i, (PyObject *)arrays[i], ports, count,
                           names[j]);
    }
  }
  return 0;
}

"""
