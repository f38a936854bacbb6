"""Table look-ups used inside the compiled loop: uniform grids, clamped at the edges, O(1)."""

from .jit import kernel_inline


@kernel_inline
def lookup1(x0, dx, table, x):
    """Linear interpolation in ``table`` sampled at x0 + i*dx, clamped to the ends."""
    n = table.shape[0]
    f = (x - x0) / dx
    if f <= 0.0:
        return table[0]
    if f >= n - 1:
        return table[n - 1]
    i = int(f)
    w = f - i
    return table[i] * (1.0 - w) + table[i + 1] * w


@kernel_inline
def lookup1_slope(x0, dx, table, x):
    """(value, slope) of :func:`lookup1`'s linear interpolant at x: the slope of the segment x lies on
    (0 where the table is clamped)."""
    n = table.shape[0]
    f = (x - x0) / dx
    if f <= 0.0:
        return table[0], 0.0
    if f >= n - 1:
        return table[n - 1], 0.0
    i = int(f)
    w = f - i
    return table[i] * (1.0 - w) + table[i + 1] * w, (table[i + 1] - table[i]) / dx


@kernel_inline
def cell(x0, dx, n, x):
    """(i, w): the cell [i, i + 1] of a uniform grid of ``n`` points x0 + i*dx that x lies in, and x's
    weight within it (0-1), clamped to the grid: the axis of :func:`lookup2`."""
    f = (x - x0) / dx
    if f < 0.0:
        f = 0.0
    elif f > n - 1:
        f = n - 1.0
    i = int(f)
    if i > n - 2:
        i = n - 2
    return i, f - i


@kernel_inline
def lookup2(x0, dx, y0, dy, table, x, y):
    """Bilinear interpolation in ``table[ix, iy]`` on a uniform grid, clamped to the edges."""
    i, wx = cell(x0, dx, table.shape[0], x)
    j, wy = cell(y0, dy, table.shape[1], y)
    return ((table[i, j] * (1.0 - wx) + table[i + 1, j] * wx) * (1.0 - wy)
            + (table[i, j + 1] * (1.0 - wx) + table[i + 1, j + 1] * wx) * wy)
