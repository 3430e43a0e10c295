"""Vectorized 2-D Perlin gradient noise in numpy (no extra dependency), for the background."""
import numpy as np


def perlin(size, cells, rng):
    """Perlin noise on a size x size grid, `cells` lattice cells across; about [-0.7, 0.7]."""
    cells = max(1, int(cells))
    angles = rng.uniform(0.0, 2 * np.pi, (cells + 1, cells + 1))
    grad = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    t = (np.arange(size) + 0.5) * (cells / size)
    i = np.minimum(t.astype(int), cells - 1)
    f = t - i
    fy, fx = f[:, None], f[None, :]

    def corner(dy, dx):
        # gradients of each pixel's (dy, dx) lattice corner: two 1-D gathers, not a 2-D one
        g = np.take(np.take(grad, i + dy, axis=0), i + dx, axis=1)
        return g[..., 0] * (fx - dx) + g[..., 1] * (fy - dy)

    def fade(x):
        return x * x * x * (x * (x * 6 - 15) + 10)

    u, v = fade(fx), fade(fy)
    top = corner(0, 0) * (1 - u) + corner(0, 1) * u
    bottom = corner(1, 0) * (1 - u) + corner(1, 1) * u
    return top * (1 - v) + bottom * v


def fractal(size, cells, rng, octaves=3, persistence=0.5):
    """Octaves of Perlin noise, rescaled to [0, 1]."""
    total = np.zeros((size, size))
    amp = 1.0
    for o in range(octaves):
        total += amp * perlin(size, cells * 2 ** o, rng)
        amp *= persistence
    lo, hi = total.min(), total.max()
    return (total - lo) / max(hi - lo, 1e-12)


def background_texture(size, colours, cells, seed):
    """RGB uint8 texture: two colours blended by fractal Perlin noise."""
    n = fractal(size, cells, np.random.default_rng(seed))[..., None]
    c = np.asarray(colours, float)
    return np.round(c[0] * (1 - n) + c[1] * n).astype(np.uint8)
