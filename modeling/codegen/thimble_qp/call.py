r"""``_thimble_qp.c``, part 3: the call (checks, the whole allocation) and the module.

Assembled by :mod:`haptic_codegen.modeling.codegen.thimble_qp.template` (``{prefix}`` is the
symbol prefix of OSQP's workspace, ``{{``/``}}`` follow ``str.format``).
"""

from __future__ import annotations

__all__ = ["CALL"]

CALL = r"""
/* ---- the call ------------------------------------------------------------------------- */
/* Read `value` as `count` doubles (C order) of shape (rows[, cols[, depth]]); 1 = shape
 * error, 2 = non-finite, -1 = Python error set. */
static int hc_read(PyObject *value, int ndim, const npy_intp *shape, double *out) {{
  PyArrayObject *array = (PyArrayObject *)PyArray_FROMANY(value, NPY_DOUBLE, 0, 0,
                                                          NPY_ARRAY_CARRAY_RO);
  npy_intp count = 1;
  int k;
  if (array == NULL) {{
    PyErr_Clear();
    return 1;
  }}
  if (PyArray_NDIM(array) != ndim) {{
    Py_DECREF(array);
    return 1;
  }}
  for (k = 0; k < ndim; ++k) {{
    if (PyArray_DIM(array, k) != shape[k]) {{
      Py_DECREF(array);
      return 1;
    }}
    count *= shape[k];
  }}
  memcpy(out, PyArray_DATA(array), (size_t)count * sizeof(double));
  Py_DECREF(array);
  for (k = 0; k < count; ++k)
    if (!isfinite(out[k])) return 2;
  return 0;
}}

/* solve(state, desired, rotations, points) ->
 *   (0, forces (2, 3), status, iterations, fallback, closed_form, polished, net_error)
 *   or (1, argument index) bad shape, (2, argument index) non-finite,
 *   (3, deviation) not rotations, (4, OSQP error code) workspace update refused. */
static PyObject *hc_solve(PyObject *self, PyObject *args) {{
  static const npy_intp desired_shape[2] = {{NT, 3}}, rotation_shape[3] = {{NT, 3, 3}},
                        point_shape[2] = {{NT, 3}};
  PyObject *capsule, *values[3], *forces_array;
  double desired[NX], rotations[9 * NT], points[3 * NT], forces[NX], q[NX], residual[6];
  const char *status = "solved";
  hc_state *s;
  long iterations = 0;
  int fallback = 0, closed_form = 0, polished = 0, solved = 1, screening, code, i, j;
  double error = 0.0, violation;
  (void)self;
  if (!PyArg_ParseTuple(args, "OOOO", &capsule, &values[0], &values[1], &values[2]))
    return NULL;
  s = hc_get_state(capsule);
  if (s == NULL) return NULL;
  code = hc_read(values[0], 2, desired_shape, desired);
  if (code) return Py_BuildValue("(ii)", code, 0);
  code = hc_read(values[1], 3, rotation_shape, rotations);
  if (code) return Py_BuildValue("(ii)", code, 1);
  code = hc_read(values[2], 2, point_shape, points);
  if (code) return Py_BuildValue("(ii)", code, 2);
  if (!s->have_geometry || memcmp(rotations, s->rotations, sizeof rotations)
      || memcmp(points, s->points, sizeof points)) {{
    double deviation = hc_rotation_deviation(rotations);
    if (!(deviation <= ROTATION_TOLERANCE)) return Py_BuildValue("(id)", 3, deviation);
    hc_set_geometry(s, rotations, points);
  }}
  if (s->shortcut && hc_violation(desired, s->f_max, s->tan_tilt) == 0.0) {{
    memcpy(forces, desired, sizeof forces);
    closed_form = 1;
    s->restart = 1;
  }} else {{
    OSQPInt failure = 0;
    if (hc_owner != s->id) {{
      failure = hc_load_all(s);
      if (!failure) {{
        if (s->have_iterate && !s->restart) osqp_warm_start(&{prefix}solver, s->x, s->y);
        else s->restart = 1;
      }}
    }} else if (!s->hessian_loaded) {{
      failure = hc_load_hessian(s);
      if (!failure) s->hessian_loaded = 1;
    }}
    if (failure) return Py_BuildValue("(il)", 4, (long)failure);
    if (s->restart) {{
      double zeros[NC] = {{0.0}};
      osqp_warm_start(&{prefix}solver, s->last, zeros);
    }}
    for (i = 0; i < NX; ++i) {{
      q[i] = 0.0;
      for (j = 0; j < NX; ++j) q[i] -= s->p[i * NX + j] * desired[j];
    }}
    osqp_update_data_vec(&{prefix}solver, q, OSQP_NULL, OSQP_NULL);
    /* With polishing: the last QP's active set first (KKT-checked, no ADMM); then a loose
     * ADMM screening pass; if its active set does not polish either, ADMM continues (warm)
     * to the configured tolerances and polishing is tried again. */
    if (s->polish && s->have_active) {{
      int guess[NC];
      memcpy(guess, s->active, sizeof guess);
      if (hc_polish(s, q, guess, forces)) {{
        memcpy(s->active, guess, sizeof guess);
        polished = 1;
        s->restart = 1;  /* OSQP's iterate is older than these forces */
        goto checked;
      }}
    }}
    screening = s->polish && s->screen > fmax(s->eps_abs, s->eps_rel);
    failure = hc_tolerances(s, screening);
    if (failure) return Py_BuildValue("(il)", 4, (long)failure);
    for (;;) {{
      osqp_solve(&{prefix}solver);
      iterations += (long){prefix}solver.info->iter;
      memcpy(forces, {prefix}solver.solution->x, sizeof forces);
      if ({prefix}solver.info->status_val == OSQP_SOLVED && s->polish) {{
        hc_active_set(s, {prefix}solver.solution->x, {prefix}solver.solution->y, s->active);
        polished = hc_polish(s, q, s->active, forces);
        s->have_active = polished;
      }}
      if (polished || !screening) break;
      screening = 0;
      failure = hc_tolerances(s, 0);
      if (failure) return Py_BuildValue("(il)", 4, (long)failure);
    }}
    s->restart = 0;
    status = {prefix}solver.info->status;
    memcpy(s->x, {prefix}solver.solution->x, sizeof s->x);
    memcpy(s->y, {prefix}solver.solution->y, sizeof s->y);
    s->have_iterate = 1;
    solved = {prefix}solver.info->status_val == OSQP_SOLVED;
  checked:
    if (solved) {{
      violation = hc_violation(forces, s->f_max, s->tan_tilt);
      if (violation > 0.0) {{
        if (violation <= 10.0 * (s->eps_abs + s->eps_rel * s->f_max)) {{
          double clipped[NX];
          hc_clip(forces, s->f_max, s->tan_tilt, clipped);
          memcpy(forces, clipped, sizeof forces);
        }} else {{
          status = "invalid solution";
          fallback = 1;
        }}
      }}
    }} else {{
      fallback = 1;
    }}
    if (fallback) {{
      hc_fallback(desired, s->f_max, s->tan_tilt, forces);
      s->restart = 1;
    }}
    for (i = 0; i < 6; ++i) {{
      residual[i] = 0.0;
      for (j = 0; j < NX; ++j) residual[i] += s->g[i * NX + j] * (forces[j] - desired[j]);
      error += residual[i] * residual[i];
    }}
    error = sqrt(error);
  }}
  memcpy(s->last, forces, sizeof forces);
  {{
    npy_intp dims[2] = {{NT, 3}};
    forces_array = PyArray_SimpleNew(2, dims, NPY_DOUBLE);
    if (forces_array == NULL) return NULL;
    memcpy(PyArray_DATA((PyArrayObject *)forces_array), forces, sizeof forces);
  }}
  return Py_BuildValue("(iNslOOOd)", 0, forces_array, status, iterations,
                       fallback ? Py_True : Py_False, closed_form ? Py_True : Py_False,
                       polished ? Py_True : Py_False, error);
}}

/* wrench_matrix(state) -> G (6, 6) of the last geometry (zeros before the first solve). */
static PyObject *hc_wrench_matrix(PyObject *self, PyObject *args) {{
  PyObject *capsule, *result;
  npy_intp dims[2] = {{6, NX}};
  hc_state *s;
  (void)self;
  if (!PyArg_ParseTuple(args, "O", &capsule)) return NULL;
  s = hc_get_state(capsule);
  if (s == NULL) return NULL;
  result = PyArray_ZEROS(2, dims, NPY_DOUBLE, 0);
  if (result != NULL && s->have_geometry)
    memcpy(PyArray_DATA((PyArrayObject *)result), s->g, sizeof s->g);
  return result;
}}

static PyMethodDef hc_methods[] = {{
  {{"new_state", hc_new_state, METH_VARARGS,
   "new_state(f_max_n, tan_tilt, w_d, lambda, eps_abs, eps_rel, max_iter, polish, shortcut)"}},
  {{"solve", hc_solve, METH_VARARGS, "solve(state, desired, rotations, points)"}},
  {{"wrench_matrix", hc_wrench_matrix, METH_VARARGS, "wrench_matrix(state) -> G (6, 6)"}},
  {{NULL, NULL, 0, NULL}}
}};

static struct PyModuleDef hc_module = {{
  PyModuleDef_HEAD_INIT, "_thimble_qp",
  "Thimble-force allocator in C on OSQP's generated solver (docs/models.md#allocator).",
  -1, hc_methods, NULL, NULL, NULL, NULL
}};

PyMODINIT_FUNC PyInit__thimble_qp(void) {{
  PyObject *module;
  import_array();
  module = PyModule_Create(&hc_module);
  if (module == NULL) return NULL;
  if (PyModule_AddStringConstant(module, "SOURCES", HC_SOURCES) < 0
      || PyModule_AddStringConstant(module, "OSQP_VERSION", osqp_version()) < 0
      || PyModule_AddIntConstant(module, "THIMBLES", NT) < 0) {{
    Py_DECREF(module);
    return NULL;
  }}
  return module;
}}
"""[1:]  # the text starts on the line after the quotes
