"""Dense Gaussian elimination with partial pivoting on local Taichi matrices.

Runtime-indexed loops (never `ti.static`-unrolled: a 28x28 unroll does not finish compiling). Rows whose
multiplier is exactly zero are skipped, which is where the sparsity of the mechanism's system pays.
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
    """Solve A x = b in place: A (n x n local matrix) is destroyed, x holds b on entry and the solution on exit.

    Returns 1, or 0 when the largest available pivot of a column is below pivot_tol (singular system)."""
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
            for j in range(k, n):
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


@ti.func
def solve4(A: ti.template(), b: ti.template()):
    """Solve a 4x4 system (unrolled; small enough to compile fast). Returns (x, ok)."""
    M = A
    x = b
    ok = 1
    for k in ti.static(range(4)):
        piv = k
        big = ti.abs(M[k, k])
        for i in ti.static(range(k + 1, 4)):
            if ti.abs(M[i, k]) > big:
                big = ti.abs(M[i, k])
                piv = i
        if big == 0.0:
            ok = 0
        for i in ti.static(range(k + 1, 4)):
            if piv == i:
                for j in ti.static(range(4)):
                    tmp = M[k, j]
                    M[k, j] = M[i, j]
                    M[i, j] = tmp
                tmp = x[k]
                x[k] = x[i]
                x[i] = tmp
        inv = 1.0 / M[k, k]
        for i in ti.static(range(k + 1, 4)):
            f = M[i, k] * inv
            for j in ti.static(range(k + 1, 4)):
                M[i, j] = M[i, j] - f * M[k, j]
            x[i] = x[i] - f * x[k]
    for k in ti.static(range(3, -1, -1)):
        acc = x[k]
        for j in ti.static(range(k + 1, 4)):
            acc = acc - M[k, j] * x[j]
        x[k] = acc / M[k, k]
    return x, ok
