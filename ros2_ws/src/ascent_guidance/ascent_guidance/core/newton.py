"""Newton's method with step-size regulation (Sec. II.C; PAPER_NOTES 14).

The step dx = -J^-1 F is capped relative to |x| and halved until the residual norm falls;
from a near start the full step is taken and convergence is quadratic. Never raises on a
numerical failure: returns ``ok = False`` with a message.
"""
from __future__ import annotations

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


def newton(fun, jac, x0, max_iter=30, tol=1e-12, step_cap=0.5, max_halvings=25):
    """Solve fun(x)[0] = 0.

    ``fun(x) -> (F, aux)``, ``jac(x, aux) -> J``. ``step_cap``: max |dx| / max(|x|, 1).
    Converged when max|F| <= tol. ``max_iter = 0`` returns the start (not converged unless
    it already satisfies tol).
    """
    x = np.array(x0, dtype=float)
    history = []
    try:
        F, aux = fun(x)
    except (FloatingPointError, ValueError, np.linalg.LinAlgError) as exc:
        return NewtonResult(x, np.full(x.size, np.nan), None, 0, False, f"residual failed: {exc}", history)
    nF = _inf_norm(F)
    history.append(nF)
    for it in range(1, max_iter + 1):
        if nF <= tol:
            return NewtonResult(x, F, aux, it - 1, True, "converged", history)
        try:
            J = jac(x, aux)
            dx, s, finite = newton_step(np.asarray(J, dtype=float), np.asarray(F, dtype=float),
                                        x, step_cap)
        except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
            return NewtonResult(x, F, aux, it - 1, False, f"singular Jacobian: {exc}", history)
        if not finite:
            return NewtonResult(x, F, aux, it - 1, False, "non-finite Newton step", history)
        accepted = False
        for _ in range(max_halvings):
            xn = x + s * dx
            try:
                Fn, auxn = fun(xn)
                nFn = _inf_norm(Fn)
            except (FloatingPointError, ValueError, np.linalg.LinAlgError):
                nFn = np.inf
            if nFn < nF:
                accepted = True
                break
            s *= 0.5
        if not accepted:
            # at the rounding floor the residual cannot fall further
            ok = nF <= 1e3 * tol
            return NewtonResult(x, F, aux, it, ok,
                                "converged (rounding floor)" if ok else
                                "step-size regulation could not reduce the residual", history)
        x, F, aux, nF = xn, Fn, auxn, nFn
        history.append(nF)
    ok = nF <= tol
    return NewtonResult(x, F, aux, max_iter, ok,
                        "converged" if ok else
                        f"iteration cap {max_iter} reached, residual {nF:.3e} > tol {tol:.1e}",
                        history)
