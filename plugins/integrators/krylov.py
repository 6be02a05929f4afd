"""Flexible GMRES for the implicit step, carrying the fluid's response along.

Right-preconditioned GMRES (Saad 1993, "A flexible inner-outer preconditioned GMRES
algorithm", SIAM J. Sci. Comput. 14) keeps the preconditioned directions ``z_j = P^-1 v_j``
and returns ``x = x0 + Z y``, so its residual is that of ``x`` whatever ``P^-1`` is: a
preconditioner applied in single precision, or one kept from an earlier step, changes the
iteration count, never what the residual test measures.  Each application of the operator
also yields the fluid's velocity response to the direction it was applied to; the response to
``x`` is then the same combination of them, which saves the implicit step its closing fluid
solve.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: the responses are kept while they take at most this many bytes (else the caller solves)
RESPONSE_BYTES = 256 * 2**20


@dataclass
class Solution:
    """The outcome of ``fgmres``."""

    x: np.ndarray
    #: the operator's side product at ``x`` (``None`` where it was not kept)
    response: np.ndarray | None
    iterations: int
    #: ``|b - A x| / |b|`` as the Arnoldi relation gives it
    residual: float
    converged: bool


def fgmres(apply: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
           precondition: Callable[[np.ndarray], np.ndarray] | None, b: np.ndarray,
           x0: np.ndarray, tolerance: float, max_iterations: int) -> Solution:
    """Solve ``A x = b`` to ``|b - A x| <= tolerance |b|`` from ``x0``, without restarts.

    ``apply(v)`` returns ``(A v, r(v))`` with ``r`` linear (the fluid's response);
    ``precondition`` approximates ``A^-1`` (``None``: the identity).
    """
    scale = float(np.linalg.norm(b))
    if scale == 0.0:
        return Solution(np.zeros_like(b), None, 0, 0.0, True)
    if np.any(x0):
        product, response0 = apply(x0)
        r0 = b - product
    else:
        r0, response0 = b.copy(), None
    beta = float(np.linalg.norm(r0))
    if beta <= tolerance * scale:
        return Solution(x0, response0, 0, beta / scale, True)
    m = max_iterations
    basis = np.empty((m + 1, b.size))
    directions = np.empty((m, b.size))
    hessenberg = np.zeros((m + 1, m))
    cosines, sines = np.zeros(m), np.zeros(m)
    g = np.zeros(m + 1)
    g[0] = beta
    basis[0] = r0 / beta
    responses: list[np.ndarray] | None = []
    residual, k = beta, 0
    while k < m:
        z = basis[k] if precondition is None else precondition(basis[k])
        directions[k] = z
        w, response = apply(z)
        if responses is not None:
            responses.append(response)
            if len(responses) * response.nbytes > RESPONSE_BYTES:
                responses = None
        # classical Gram-Schmidt, twice (as accurate as modified, in two matrix products)
        h = basis[:k + 1] @ w
        w = w - h @ basis[:k + 1]
        correction = basis[:k + 1] @ w
        w -= correction @ basis[:k + 1]
        h += correction
        hessenberg[:k + 1, k] = h
        norm = float(np.linalg.norm(w))
        hessenberg[k + 1, k] = norm
        for i in range(k):  # the earlier rotations, on the new column
            a, c = hessenberg[i, k], hessenberg[i + 1, k]
            hessenberg[i, k] = cosines[i] * a + sines[i] * c
            hessenberg[i + 1, k] = -sines[i] * a + cosines[i] * c
        a, c = hessenberg[k, k], hessenberg[k + 1, k]
        radius = float(np.hypot(a, c))
        cosines[k], sines[k] = (1.0, 0.0) if radius == 0.0 else (a / radius, c / radius)
        hessenberg[k, k] = radius
        hessenberg[k + 1, k] = 0.0
        g[k + 1] = -sines[k] * g[k]
        g[k] = cosines[k] * g[k]
        residual = abs(float(g[k + 1]))
        k += 1
        if residual <= tolerance * scale or norm == 0.0:  # converged, or the exact solution
            break
        basis[k] = w / norm
    y = _back_substitution(hessenberg[:k, :k], g[:k])
    x = x0 + y @ directions[:k]
    response = None
    if responses is not None:
        response = y @ np.asarray(responses)
        if response0 is not None:
            response += response0
    converged = residual <= tolerance * scale and bool(np.all(np.isfinite(x)))
    return Solution(x, response, k, residual / scale, converged)


def _back_substitution(upper: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``upper^-1 rhs`` for the (small) triangular factor of the rotated Hessenberg matrix."""
    y = np.zeros_like(rhs)
    for i in range(rhs.size - 1, -1, -1):
        y[i] = (rhs[i] - upper[i, i + 1:] @ y[i + 1:]) / upper[i, i]
    return y
