"""Newton's method with step-size regulation (Sec. II.C; PAPER_NOTES 14).

The step dx = -J^-1 F is capped relative to |x| and halved until the residual norm falls;
from a near start the full step is taken and convergence is quadratic. Never raises on a
numerical failure: returns ``ok = False`` with a message.

The iteration is written once (:func:`_loop`) and bound to its residual and Jacobian by
:func:`bind`: compiled with the compiled inner-loop residual (:mod:`.inner`, the outer
loop's fixed-node solves) and as Python with any callables (:func:`newton`).
"""
from __future__ import annotations

import types
from dataclasses import dataclass

import numpy as np

from vehicle_sim.jit import njit


@dataclass
class NewtonResult:
    x: np.ndarray
    residual: np.ndarray
    aux: object
    iterations: int
    ok: bool
    message: str
    history: list


@njit
def _inf_norm(F) -> float:
    """max |F|, or inf unless every entry is finite (one reduction: a NaN or an infinite
    entry makes the maximum NaN or inf)."""
    m = np.max(np.abs(F))
    return m if m < np.inf else np.inf


@njit
def _amax(x, y):
    """max |x - y| over 1-D arrays of one size (NaN when an entry is NaN, 0.0 when empty):
    the value of float(np.max(np.abs(x - y))) without the temporaries."""
    if y.size != x.size:
        raise ValueError("_amax: operands of different sizes")
    return _max_abs(x, y, True)


@njit
def _amax1(x):
    """max |x| over a 1-D array (NaN when an entry is NaN, 0.0 when empty)."""
    return _max_abs(x, x, False)


@njit
def _max_abs(x, y, diff):
    """max |x - y| (``diff``) or max |x|, the first NaN ending the scan."""
    m = 0.0
    for i in range(x.size):
        a = abs(x[i] - y[i]) if diff else abs(x[i])
        if a > m or a != a:
            m = a
            if a != a:
                break
    return m


@njit
def newton_step(J, F, x, step_cap):
    """(dx = -J^-1 F, the step length s <= 1 that caps |s dx| at step_cap max(|x|, 1),
    whether dx is finite; a non-finite J or F gives no step); a singular J raises
    numpy.linalg.LinAlgError."""
    if not (np.all(np.isfinite(J)) and np.all(np.isfinite(F))):
        return np.full(F.size, np.nan), 0.0, False
    dx = -np.linalg.solve(J, F)
    s = 1.0
    cap = step_cap * max(np.sqrt(np.sum(x * x)), 1.0)
    ndx = np.sqrt(np.sum(dx * dx))
    if ndx > cap:
        s = cap / ndx
    return dx, s, np.all(np.isfinite(dx))


# statuses of the iteration (_loop)
CONVERGED, CAP, SINGULAR, NONFINITE_STEP, NO_DECREASE, ROUNDING_FLOOR, RESIDUAL_FAILED = range(7)


def RESIDUAL(x, data):
    """Placeholder of :func:`_loop`'s residual (replaced by :func:`bind`)."""
    raise NotImplementedError("newton._loop: RESIDUAL is bound by newton.bind")


def JACOBIAN(x, aux, data):
    """Placeholder of :func:`_loop`'s Jacobian (replaced by :func:`bind`)."""
    raise NotImplementedError("newton._loop: JACOBIAN is bound by newton.bind")


def STEP(J, F, x, step_cap, data):
    """Placeholder of :func:`_loop`'s step (:func:`newton_step`, replaced by :func:`bind`)."""
    raise NotImplementedError("newton._loop: STEP is bound by newton.bind")


def RAISED(aux):
    """Placeholder of :func:`_loop`'s test for a residual that raised (replaced by
    :func:`bind`)."""
    raise NotImplementedError("newton._loop: RAISED is bound by newton.bind")


def _loop(data, x0, max_iter, tol, step_cap, max_halvings):
    """The iteration, written once (module docstring). Its globals ``RESIDUAL(x, data) ->
    (F, aux)``, ``JACOBIAN(x, aux, data) -> J``, ``STEP`` (:func:`newton_step`) and
    ``RAISED(aux)`` (the start residual raised: no iterate) are bound by :func:`bind`:
    compiled with the compiled residual of the inner loop (:mod:`.inner`), or to the
    Python callables of :func:`newton`. Returns (x, F, aux, iterations, status, max|F|, the
    residual norms of the accepted iterates)."""
    x = x0.copy()
    hist = np.empty(max(max_iter, 0) + 1)
    F, aux = RESIDUAL(x, data)
    nF = _inf_norm(F)
    hist[0] = nF
    nh = 1
    if RAISED(aux):
        return x, F, aux, 0, RESIDUAL_FAILED, nF, hist[:nh]
    for it in range(1, max_iter + 1):
        if nF <= tol:
            return x, F, aux, it - 1, CONVERGED, nF, hist[:nh]
        dx = np.zeros(x.size)
        s = 0.0
        finite = False
        try:
            J = JACOBIAN(x, aux, data)
            dx, s, finite = STEP(J, F, x, step_cap, data)
        except Exception:
            return x, F, aux, it - 1, SINGULAR, nF, hist[:nh]
        if not finite:
            return x, F, aux, it - 1, NONFINITE_STEP, nF, hist[:nh]
        accepted = False
        xn, Fn, auxn, nFn = x, F, aux, nF
        for _ in range(max_halvings):
            xn = x + s * dx
            Fn, auxn = RESIDUAL(xn, data)
            nFn = _inf_norm(Fn)
            if nFn < nF:
                accepted = True
                break
            s *= 0.5
        if not accepted:
            # at the rounding floor the residual cannot fall further
            return x, F, aux, it, (ROUNDING_FLOOR if nF <= 1e3 * tol else NO_DECREASE), nF, \
                hist[:nh]
        x, F, aux, nF = xn, Fn, auxn, nFn
        hist[nh] = nF
        nh += 1
    return x, F, aux, max_iter, (CONVERGED if nF <= tol else CAP), nF, hist[:nh]


def bind(residual, jacobian, name: str, step=None, raised=None):
    """:func:`_loop` with its ``RESIDUAL``, ``JACOBIAN``, ``STEP`` and ``RAISED`` bound
    (the same code object, so one algorithm whether it runs compiled or as Python; the
    module's other globals as they are now: patching them later does not reach a binding).
    ``name``: unique per binding (the kernel cache of :mod:`vehicle_sim.jit` keys a compiled
    binding by it); ``raised``: default never (a compiled residual does not raise)."""
    g = dict(_loop.__globals__, RESIDUAL=residual, JACOBIAN=jacobian,
             STEP=_step if step is None else step, RAISED=_never if raised is None else raised)
    f = types.FunctionType(_loop.__code__, g, name, _loop.__defaults__)
    f.__qualname__ = name
    return f


@njit
def _never(aux):
    return False


@njit
def _step(J, F, x, step_cap, data):
    return newton_step(J, F, x, step_cap)


def _py_residual(x, data):
    return data[0](x)


def _py_jacobian(x, aux, data):
    return data[1](x, aux)


def _py_step(J, F, x, step_cap, data):
    try:
        return newton_step(J, F, x, step_cap)
    except BaseException as exc:       # ends the iteration (SINGULAR): kept for newton()
        data[2].append(exc)
        raise


class _Raised:
    """The ``aux`` of a Python residual that raised (:func:`newton`)."""


_RAISED = _Raised()
_python_loop = bind(_py_residual, _py_jacobian, "_python_loop", step=_py_step,
                    raised=lambda aux: aux is _RAISED)
_CAUGHT = (FloatingPointError, ValueError, np.linalg.LinAlgError)


def result(out, tol, max_iter, detail: str = "") -> NewtonResult:
    """A :class:`NewtonResult` from the tuple of :func:`_loop` (``detail``: the text of the
    exception behind a failed residual or Jacobian, if known)."""
    x, F, aux, its, status, nF, hist = out
    tail = f": {detail}" if detail else ""
    if status == CONVERGED:
        msg = "converged"
    elif status == CAP:
        msg = f"iteration cap {max_iter} reached, residual {nF:.3e} > tol {tol:.1e}"
    else:
        msg = {SINGULAR: "singular Jacobian" + tail, NONFINITE_STEP: "non-finite Newton step",
               NO_DECREASE: "step-size regulation could not reduce the residual",
               ROUNDING_FLOOR: "converged (rounding floor)",
               RESIDUAL_FAILED: "residual failed" + tail}[status]
    ok = status in (CONVERGED, ROUNDING_FLOOR)
    if status == RESIDUAL_FAILED:
        return NewtonResult(x, np.full(x.size, np.nan), None, 0, False, msg, hist.tolist())
    return NewtonResult(x, F, aux, int(its), ok, msg, hist.tolist())


# the step-size regulation of every Newton here: |dx| capped at STEP_CAP max(|x|, 1), at
# most MAX_HALVINGS halvings of a step that does not reduce the residual
STEP_CAP, MAX_HALVINGS = 0.5, 25


def newton(fun, jac, x0, max_iter=30, tol=1e-12, step_cap=STEP_CAP,
           max_halvings=MAX_HALVINGS):
    """Solve fun(x)[0] = 0.

    ``fun(x) -> (F, aux)``, ``jac(x, aux) -> J``. ``step_cap``: max |dx| / max(|x|, 1).
    Converged when max|F| <= tol. ``max_iter = 0`` returns the start (not converged unless
    it already satisfies tol). A residual that raises a FloatingPointError, ValueError or
    LinAlgError counts as not finite (the start: "residual failed: ..."), a Jacobian or
    step that raises one ends with "singular Jacobian: ..."; other exceptions propagate.
    """
    x = np.array(x0, dtype=float)
    f_err: list = []
    stop_err: list = []          # what ended the iteration in the Jacobian or the step
    start = [True]

    def f(xx):
        try:
            F, aux = fun(xx)
        except _CAUGHT as exc:
            f_err.append(exc)
            # the start has no iterate (RESIDUAL_FAILED); later a failed trial step
            return np.full(xx.size, np.nan), (_RAISED if start[0] else None)
        finally:
            start[0] = False
        return np.asarray(F, dtype=float), aux

    def j(xx, aux):
        try:
            return np.asarray(jac(xx, aux), dtype=float)
        except BaseException as exc:      # ends the iteration (SINGULAR); re-raised below
            stop_err.append(exc)          # unless one of _CAUGHT
            raise

    out = _python_loop((f, j, stop_err), x, max_iter, tol, step_cap, max_halvings)
    status = out[4]
    detail = ""
    if status == SINGULAR and stop_err:
        if not isinstance(stop_err[0], _CAUGHT):
            raise stop_err[0]
        detail = str(stop_err[0])
    elif status == RESIDUAL_FAILED:      # RAISED: only after a caught exception
        detail = str(f_err[0])
    return result(out, tol, max_iter, detail)
