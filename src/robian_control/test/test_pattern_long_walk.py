"""The pattern's pelvis-height LP stays sparse: its size grows with the walk, not its square.

A walk of N cycles plans a pelvis-height curve over the whole schedule (an LP over a cubic
B-spline with knots every 0.05 s). Dense, its constraint blocks grew with the square of the
walk's length (100 cycles: 1.5 GB; 300 cycles got the planner killed). Plain Python and
scipy, checked against the spline's own evaluation (no model, well under a second).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import BSpline

from robian_control.pattern.retarget import (
    _column_sums,
    _rows_times,
    _second_derivative_matrix,
)


def _knots(t_end: float, knot: float = 0.05) -> np.ndarray:
    # as retarget._pelvis_height: clamped cubic knots every `knot` seconds
    inner = np.linspace(0.0, t_end, max(4, int(round(t_end / knot))) + 1)
    return np.r_[[0.0] * 3, inner, [t_end] * 3]


def test_second_derivative_matrix_is_the_splines_second_derivative_with_k_plus_1_per_row():
    t = np.arange(0, 1201) * 5e-3  # a 6 s walk at the planner's 200 Hz
    knots = _knots(float(t[-1]))
    nb = len(knots) - 4
    dd = _second_derivative_matrix(t, knots)
    assert dd.shape == (len(t), nb)
    # a cubic B-spline's value at t depends on 4 basis functions: nothing else is stored
    assert dd.nnz <= 4 * len(t)
    assert np.diff(dd.tocsr().indptr).max() <= 4
    coef = np.random.default_rng(1).normal(size=nb)
    np.testing.assert_allclose(
        dd @ coef, BSpline(knots, coef, 3).derivative(2)(t), rtol=1e-9, atol=1e-6
    )
    # the basis sums to one everywhere, so its second derivatives sum to zero
    np.testing.assert_allclose(dd @ np.ones(nb), 0.0, atol=1e-6)


def test_column_sums_and_blocked_products_are_those_of_the_dense_matrix():
    t = np.arange(0, 801) * 5e-3
    knots = _knots(float(t[-1]))
    basis = BSpline.design_matrix(t, knots, 3).tocsc()
    basis.eliminate_zeros()
    basis.sort_indices()
    dense = basis.toarray()
    np.testing.assert_allclose(_column_sums(basis), dense.sum(axis=0), rtol=1e-12)
    x = np.random.default_rng(2).normal(size=basis.shape[1])
    # blocks smaller than the matrix, the last one partial
    np.testing.assert_allclose(_rows_times(basis.tocsr(), x, rows=300), dense @ x, rtol=1e-12)


def test_the_lp_matrices_grow_linearly_with_the_walk():
    # ten times the walk: about ten times the stored entries (dense: a hundred times)
    sizes = []
    for t_end in (6.0, 60.0):
        t = np.arange(0, int(round(t_end / 5e-3)) + 1) * 5e-3
        sizes.append(_second_derivative_matrix(t, _knots(t_end)).nnz)
    assert 9.0 < sizes[1] / sizes[0] < 11.0
