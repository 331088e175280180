"""Gaussian elimination with partial pivoting on local Taichi matrices, block by block.

Runtime-indexed loops (never `ti.static`-unrolled: a 28x28 unroll does not finish compiling). Rows whose
multiplier is exactly zero are skipped. The 28x28 system, stored in its block lower triangular order
(kernels/mechanism.py), is solved one diagonal block at a time with partial pivoting inside each block; a
dense system is the one-block case.
"""
import taichi as ti


@ti.func
def solve_block_lower(A: ti.template(), x: ti.template(), blocks: ti.template(), pivot_tol: ti.f64):
    """Solve a block lower triangular system A x = b in place (x holds b on entry, the solution on exit).

    blocks: static ((start, end), ...) of the diagonal blocks. Each diagonal block is solved by Gaussian
    elimination with partial pivoting; its solution is then subtracted from the right-hand sides below (block
    forward substitution). Entries above the diagonal blocks are never read. Returns 0 if a pivot is below
    pivot_tol (singular system), else 1."""
    n = ti.static(A.n)
    ok = 1
    for blk in ti.static(blocks):
        s, e = ti.static(blk[0], blk[1])
        for k in range(s, e):
            piv = k
            big = ti.abs(A[k, k])
            for i in range(k + 1, e):
                if ti.abs(A[i, k]) > big:
                    big = ti.abs(A[i, k])
                    piv = i
            if big <= pivot_tol:
                ok = 0
            if piv != k:
                for j in range(s, e):
                    tmp = A[k, j]
                    A[k, j] = A[piv, j]
                    A[piv, j] = tmp
                tmp = x[k]
                x[k] = x[piv]
                x[piv] = tmp
            inv = 1.0 / A[k, k]
            for i in range(k + 1, e):
                f = A[i, k] * inv
                if f != 0.0:
                    for j in range(k + 1, e):
                        A[i, j] = A[i, j] - f * A[k, j]
                    x[i] = x[i] - f * x[k]
        for kk in range(e - s):
            k = e - 1 - kk
            acc = x[k]
            for j in range(k + 1, e):
                acc = acc - A[k, j] * x[j]
            x[k] = acc / A[k, k]
        for i in range(e, n):
            acc = x[i]
            for j in range(s, e):
                if A[i, j] != 0.0:
                    acc = acc - A[i, j] * x[j]
            x[i] = acc
    return ok


@ti.func
def solve_dense(A: ti.template(), x: ti.template(), pivot_tol: ti.f64):
    """Solve a dense A x = b in place (one diagonal block: classical partial pivoting). Returns ok as above."""
    return solve_block_lower(A, x, ti.static(((0, A.n),)), pivot_tol)
