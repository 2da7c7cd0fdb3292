"""Analytic test fields: volumes sampled from closed-form functions, and the exact surface
(ray hits on the function's own isosurface, not on its trilinear reconstruction) that the
benchmark measures every mode against.

    python3 Data/analytic.py sphere 128 out.vti     # write a field as .vti

Each field is defined on the cube [-1, 1]^3 and sampled at n^3 voxel centres on the
cube's corners (spacing 2 / (n - 1)), as float32.
"""
import math
import sys

import numpy as np

# name -> (function of (x, y, z) arrays, default isovalue, what it is)
FIELDS = {
    "sphere": (lambda x, y, z: np.sqrt(x * x + y * y + z * z), 0.6,
               "distance from the centre; the isosurface is a sphere of radius 0.6"),
    "torus": (lambda x, y, z: (np.sqrt(x * x + y * y) - 0.55) ** 2 + z * z, 0.04,
              "squared distance from a circle of radius 0.55; a torus of tube radius 0.2"),
    # Marschner & Lobb 1994, fM = 6, alpha = 0.25: the standard reconstruction test signal.
    "marschner_lobb": (lambda x, y, z: (1.0 - np.sin(math.pi * z / 2.0) + 0.25 * (
        1.0 + np.cos(2.0 * math.pi * 6.0 * np.cos(math.pi * np.sqrt(x * x + y * y) / 2.0)))) / 2.5, 0.5,
        "Marschner-Lobb signal (fM 6, alpha 0.25); high frequencies near the aliasing limit"),
}


def sample(name, n):
    """The field `name` sampled on n^3 points of [-1, 1]^3, as a C-ordered (z, y, x) float32 array."""
    f = FIELDS[name][0]
    c = np.linspace(-1.0, 1.0, n)
    z, y, x = np.meshgrid(c, c, c, indexing="ij")
    return f(x, y, z).astype(np.float32)


def make_image(name, n):
    """A vtkImageData with the sampled field as point scalars named `name`."""
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonDataModel import vtkImageData

    values = sample(name, n)
    image = vtkImageData()
    image.SetDimensions(n, n, n)
    image.SetSpacing(2.0 / (n - 1), 2.0 / (n - 1), 2.0 / (n - 1))
    image.SetOrigin(-1.0, -1.0, -1.0)
    array = numpy_to_vtk(values.ravel(), deep=1)
    array.SetName(name)
    image.GetPointData().SetScalars(array)
    return image


def _box_span(origin, direction, lo, hi):
    """Per-ray [t0, t1] inside the box lo..hi (t0 > t1 where the ray misses)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / direction
        ta = (lo - origin) * inv
        tb = (hi - origin) * inv
    t0 = np.nanmax(np.minimum(ta, tb), axis=-1)
    t1 = np.nanmin(np.maximum(ta, tb), axis=-1)
    return np.maximum(t0, 0.0), t1


def exact_hits(name, iso, origin, direction, lo=-1.0, hi=1.0, step=None):
    """Ray parameter of the first crossing of f = iso inside the box, per ray (NaN: none).

    origin, direction: (..., 3) arrays, direction unit length. The sphere is solved in
    closed form; other fields are marched with `step` (default 1/2000 of the cube) and
    the bracket refined by 40 bisections; the benchmark passes a quarter voxel of the
    sampled volume, finer than any feature the samples can hold.
    """
    f = FIELDS[name][0]
    shape = origin.shape[:-1]
    o = origin.reshape(-1, 3).astype(np.float64)
    d = direction.reshape(-1, 3).astype(np.float64)
    t0, t1 = _box_span(o, d, lo, hi)
    result = np.full(o.shape[0], np.nan)
    if name == "sphere":
        b = np.einsum("ij,ij->i", o, d)
        c = np.einsum("ij,ij->i", o, o) - iso * iso
        disc = b * b - c
        ok = disc >= 0
        root = np.sqrt(np.where(ok, disc, 0.0))
        near, far = -b - root, -b + root
        # The first root at or after the box entry, if it is still inside the box.
        t = np.where(near >= t0, near, far)
        ok &= (t >= t0) & (t <= t1)
        result[ok] = t[ok]
        return result.reshape(shape)
    step = step or float(np.min(np.asarray(hi) - np.asarray(lo))) / 2000.0
    live = np.nonzero(t0 < t1)[0]
    chunk = 1 << 14
    for start in range(0, live.size, chunk):
        idx = live[start:start + chunk]
        oo, dd, ta, tb = o[idx], d[idx], t0[idx], t1[idx]
        count = int(np.ceil((tb - ta).max() / step)) + 1
        ts = ta[:, None] + step * np.arange(count)[None, :]
        ts = np.minimum(ts, tb[:, None])
        p = oo[:, None, :] + ts[..., None] * dd[:, None, :]
        g = f(p[..., 0], p[..., 1], p[..., 2]) - iso
        inside = np.signbit(g)
        change = inside[:, 1:] != inside[:, :-1]
        found = change.any(axis=1)
        k = np.argmax(change, axis=1)
        rows = np.nonzero(found)[0]
        a, b = ts[rows, k[rows]], ts[rows, k[rows] + 1]
        ga = g[rows, k[rows]]
        for _ in range(40):
            m = 0.5 * (a + b)
            pm = oo[rows] + m[:, None] * dd[rows]
            gm = f(pm[:, 0], pm[:, 1], pm[:, 2]) - iso
            same = np.signbit(gm) == np.signbit(ga)
            a = np.where(same, m, a)
            ga = np.where(same, gm, ga)
            b = np.where(same, b, m)
        result[idx[rows]] = 0.5 * (a + b)
    return result.reshape(shape)


if __name__ == "__main__":
    if len(sys.argv) != 4 or sys.argv[1] not in FIELDS:
        sys.exit(f"usage: analytic.py {{{'|'.join(FIELDS)}}} N OUT.vti")
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

    w = vtkXMLImageDataWriter()
    w.SetFileName(sys.argv[3])
    w.SetInputData(make_image(sys.argv[1], int(sys.argv[2])))
    w.Write()
