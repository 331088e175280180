"""Gaussian elimination with partial pivoting on small local Taichi matrices (4x4 loop Jacobians, the 5x5 force
core of kernels/dynamics.py).

Runtime-indexed loops (never `ti.static`-unrolled: unrolls multiply the compile time). Rows whose multiplier is
exactly zero are skipped.
"""
import taichi as ti


@ti.func
def solve_dense(A: ti.template(), x: ti.template(), pivot_tol: ti.f64):
    """Solve A x = b in place (x holds b on entry, the solution on exit; A is overwritten). Returns 0 if a pivot
    is below pivot_tol (singular system), else 1."""
    n = ti.static(A.n)
    ok = 1
    for k in range(n):
        piv = k
        big = ti.abs(A[k, k])
        for i in range(k + 1, n):
            if ti.abs(A[i, k]) > big:
                big = ti.abs(A[i, k])
                piv = i
        if big <= pivot_tol:
            ok = 0
        if piv != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[piv, j]
                A[piv, j] = tmp
            tmp = x[k]
            x[k] = x[piv]
            x[piv] = tmp
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            f = A[i, k] * inv
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] = A[i, j] - f * A[k, j]
                x[i] = x[i] - f * x[k]
    for kk in range(n):
        k = n - 1 - kk
        acc = x[k]
        for j in range(k + 1, n):
            acc = acc - A[k, j] * x[j]
        x[k] = acc / A[k, k]
    return ok
