"""Kernel part: the matrix products, transposes and the solve of both filters' kernels.

Imported by fmus/estimator/kalman_flow_kernel.py and adaptive_flow_kernel.py (and their
parts), and compiled into each of their twins; it has no exports of its own.  The twins
are built without BLAS (docs/kernels.md, "No BLAS"), so every product and solve is
written out as loops here, once.  Interpreted, the loops would be slow:
fmus/estimator/kalman.py and adaptive_kalman.py put numpy's one-call equivalents in
their place (``compiled.substitute_helpers``: the same mathematics).

Operands must be C-contiguous: Pythran 0.19 computes garbage when a transposed view
enters a broadcast expression (found by tests/unit/test_kernel_equivalence.py), so a
transpose is made as a new array (:func:`transposed`, :func:`transpose_into`).
"""
import numpy as np


def product_into(a, b, out):
    """out = a @ b, as the sum over k of a[i, k] b[k, j], k ascending, for C-contiguous a and b.

    A zero a[i, k] is skipped: the Jacobian A of eq 39 has 35 nonzeros of 144, I - K H of
    kalman_flow_kernel_update.correct_into has its unmeasured columns of the identity, and
    the adaptive filter's left operands are sparse (A's rows 12.. and position columns;
    the top rows of Phi; the gain's consider rows).  Skipping changes no bit when b is
    finite: a product 0 * b[k, j] is +-0, and a sum that starts at +0 (and so is never
    -0) is unchanged by adding +-0 in IEEE 754 arithmetic.  (An infinite b[k, j] times a
    zero a[i, k] would have given NaN; skipped, the result stays infinite, which is
    non-finite alike.)
    """
    for i in range(a.shape[0]):
        for j in range(b.shape[1]):
            out[i, j] = 0.0
        for k in range(a.shape[1]):
            a_ik = a[i, k]
            if a_ik != 0.0:
                for j in range(b.shape[1]):
                    out[i, j] += a_ik * b[k, j]


def add_product(product, a, b):
    """product += a @ b, in place, in :func:`product_into`'s order and skipping a's zeros
    alike (so on a zeroed ``product`` it is :func:`product_into`, bit for bit)."""
    for i in range(a.shape[0]):
        for k in range(a.shape[1]):
            a_ik = a[i, k]
            if a_ik != 0.0:
                for j in range(b.shape[1]):
                    product[i, j] += a_ik * b[k, j]


def matmul(a, b):
    """a @ b as a new array (:func:`add_product` on zeros).  Callers pass plain contiguous
    arrays (:func:`transposed`), never views."""
    product = np.zeros((a.shape[0], b.shape[1]))
    add_product(product, a, b)
    return product


def transposed(m):
    """m' as a new C-contiguous array."""
    return np.ascontiguousarray(m.T)


def transpose_into(a, out):
    """out = a'."""
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            out[j, i] = a[i, j]


def identity_into(out):
    """out = I."""
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            out[i, j] = 0.0
        out[i, i] = 1.0


def symmetric_part_into(p, out):
    """out = (P + P') / 2: a covariance kept exactly symmetric after each flow."""
    for i in range(p.shape[0]):
        for j in range(p.shape[1]):
            out[i, j] = 0.5 * (p[i, j] + p[j, i])


def solve_spd(s, b):
    """s^-1 b for a symmetric positive definite s (an innovation covariance), by
    Gauss-Jordan elimination (interpreted, numpy's LAPACK solver takes its place).

    Without pivoting: elimination on a symmetric positive definite matrix is stable
    without it (Golub and Van Loan, Matrix Computations, 4th ed., 4.2).  Written out in
    place on copies: step k divides row k by the pivot and subtracts a[i, k] times it
    from every other row (a zero a[i, k] skipped), in b and in the columns of s after k
    (s's other columns are never read again).  Each column of b is solved by the same
    operations whatever the other columns hold, so the adaptive filter's consider
    columns leave its own alone.
    """
    a = s.copy()
    x = b.copy()
    m = a.shape[0]
    columns = x.shape[1]
    for k in range(m):
        pivot = a[k, k]
        for j in range(k + 1, m):
            a[k, j] = a[k, j] / pivot
        for j in range(columns):
            x[k, j] = x[k, j] / pivot
        for i in range(m):
            factor = a[i, k]
            if i != k and factor != 0.0:
                for j in range(k + 1, m):
                    a[i, j] -= factor * a[k, j]
                for j in range(columns):
                    x[i, j] -= factor * x[k, j]
    return x
