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
def lookup2(x0, dx, y0, dy, table, x, y):
    """Bilinear interpolation in ``table[ix, iy]`` on a uniform grid, clamped to the edges."""
    nx = table.shape[0]
    ny = table.shape[1]
    fx = (x - x0) / dx
    fy = (y - y0) / dy
    if fx < 0.0:
        fx = 0.0
    elif fx > nx - 1:
        fx = nx - 1.0
    if fy < 0.0:
        fy = 0.0
    elif fy > ny - 1:
        fy = ny - 1.0
    i = int(fx)
    j = int(fy)
    if i > nx - 2:
        i = nx - 2
    if j > ny - 2:
        j = ny - 2
    wx = fx - i
    wy = fy - j
    return ((table[i, j] * (1.0 - wx) + table[i + 1, j] * wx) * (1.0 - wy)
            + (table[i, j + 1] * (1.0 - wx) + table[i + 1, j + 1] * wx) * wy)
