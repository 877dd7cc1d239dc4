"""HG guidance core (Sec. II and Appendix of Calise, Melamed & Lee, JGCD 1998); numpy and its
compiled kernels (numba, :mod:`vehicle_sim.jit`), no ROS.

Public API: :class:`Environment`, :class:`GuidanceProblem`, :class:`SolveOptions`,
:func:`solve` -> :class:`GuidanceResult` (``body_axis(t)``, ``warm_start_data()``),
:class:`GuidanceInputError`.

Modules (one concern each):
  nondim        units of Eqs. 6-7 (m_bar = the vehicle's launch mass)
  segments      Fig. 2 node placement, phase structure, mass laws (Eqs. 29, 31, 34, 37, 40)
  grid          node placement inside phases 1, 2 (equidistributed |dp_V/dt|^(1/3); not in
                the paper, SolveOptions.node_grid)
  vacuum        closed-form state/costate propagation, Simpson thrust integrals (Eqs. 26-38)
  terminal      Psi of Eqs. 12, 22 and partials (A14-A17), the corrected jump (Eqs. 23-25,
                A10-A11), the mass costate lambda_m (PAPER_NOTES 1)
  variational   the Appendix sweep and Jacobian (A1-A16)
  newton        Newton with step-size regulation (one iteration, compiled or as Python)
  inner         the inner loop's Newton on lambda_0 compiled (residual, Jacobian, iteration)
  atmospheric   collocation terms p_V, q_V, q_R with analytic partials (Eqs. 4, 15, 20, 39),
                the homotopy gain (Eq. 42)
  outer         the outer loop of Fig. 3 (Eq. 41, lagged lambda_m, filter, Anderson)
  warmstart     re-solves from a previous solution
  problem       problem / result objects and solve()
"""
from .errors import GuidanceInputError
from .problem import (Environment, GuidanceProblem, GuidanceResult, SolveOptions, solve,
                      STATUS_CONVERGED, STATUS_ITERATIONS, STATUS_NUMERICAL, STATUS_STRUCTURE)

__all__ = ["Environment", "GuidanceProblem", "GuidanceResult", "SolveOptions", "solve",
           "GuidanceInputError", "STATUS_CONVERGED", "STATUS_ITERATIONS", "STATUS_NUMERICAL",
           "STATUS_STRUCTURE"]
