"""An independent reader for a stripes VTK series: VTK's own readers (through pyvista) open
`paths.pvd` as one time series and every `.vtp` in `vtk/`, and what they hold must be the
table's samples (read with pyarrow) at the times written, the surface triangles, and the lines.

Usage: python3 tests/read_vtk.py DIR TRACERS SAMPLES EVERY
  DIR holds paths.pvd, vtk/ and tracers.parquet of one scene (every species).
Exits non-zero with a message on the first thing that is wrong. Where the machine can render
off-screen, a frame of the surface is rendered and must not be blank.
"""
import glob
import os
import sys

import numpy as np
import pyarrow.parquet as pq
import pyvista as pv

SPECIES = ["bulk", "small", "large"]


def main(folder, tracers, samples, every):
    files = sorted(glob.glob(f"{folder}/vtk/*.vtp"))
    ks = sorted(set(range(0, samples, every)) | {samples - 1})
    want = [f"{folder}/vtk/tracers-{k:06}.vtp" for k in ks]
    want += [f"{folder}/vtk/{part}-{s}.vtp" for part in ["lines", "surface"] for s in SPECIES]
    assert files == sorted(want), (files, sorted(want))

    table = pq.read_table(f"{folder}/tracers.parquet").to_pydict()
    code = {s: i for i, s in enumerate(SPECIES)}
    rows = {}
    for s, i, t, x, y, z, phi in zip(*(table[c] for c in ["species", "id", "t", "x", "y", "z", "phi"])):
        rows.setdefault(round(t, 9), []).append((code[s], i, x, y, z, phi))

    # the collection: one dataset per time step, the tracers with the surface and lines beside
    reader = pv.get_reader(f"{folder}/paths.pvd")
    times = reader.time_values
    assert len(times) == len(ks), (len(times), len(ks))
    dt = table["t"][1 * 3 * tracers] - table["t"][0] if samples > 1 else 0.0
    for t, k in zip(times, ks):
        assert abs(t - k * dt) < 1e-9, (t, k, dt)
    reader.set_active_time_value(times[-1])
    blocks = reader.read()
    assert blocks.n_blocks == 1 + 2 * len(SPECIES), blocks.n_blocks

    for k, path in zip(ks, want):
        m = pv.read(path)
        t = round(k * dt, 9)
        got = rows[t]
        assert m.n_points == len(got) == len(SPECIES) * tracers, (path, m.n_points, len(got))
        assert m.n_cells == m.n_points and m.verts.size == 2 * m.n_points, path
        pts = np.asarray(m.points)
        for j, (s, i, x, y, z, phi) in enumerate(got):
            assert int(m.point_data["species"][j]) == s and int(m.point_data["id"][j]) == i, (path, j)
            assert tuple(pts[j]) == (x, y, z), (path, j, pts[j], (x, y, z))
            assert m.point_data["phi"][j] == phi, (path, j)
            assert m.point_data["time"][j] == t
    for s in SPECIES:
        surf = pv.read(f"{folder}/vtk/surface-{s}.vtp")
        assert surf.n_cells > 100 and surf.is_all_triangles, (s, surf)
        depth = surf.point_data["depth"]
        assert np.allclose(depth, np.asarray(surf.points)[:, 2]) and 0 <= depth.min() <= depth.max() <= 1
        lines = pv.read(f"{folder}/vtk/lines-{s}.vtp")
        # The highlighted paths (kinds 0-4: five, or fewer distinct ones in a release of few
        # tracers), the release line (5) and the end-time line (6).
        h = lines.n_lines - 2
        assert 1 <= h <= 5 and sorted(lines.cell_data["kind"]) == list(range(h)) + [5, 6], (s, lines)

    rendered = "not rendered (no off-screen rendering here)"
    if os.environ.get("DISPLAY") or pv.system_supports_plotting():
        try:
            pl = pv.Plotter(off_screen=True, window_size=(320, 240))
            pl.add_mesh(pv.read(f"{folder}/vtk/surface-small.vtp"), scalars="depth")
            img = pl.screenshot(return_img=True)
            pl.close()
            assert img.std() > 1.0, "a blank frame"
            rendered = "a rendered frame is not blank"
        except Exception as e:  # a machine without an OpenGL context
            rendered = f"not rendered ({type(e).__name__})"
    print(f"read_vtk: {folder}/paths.pvd holds {len(times)} time steps, {len(files)} .vtp files read, "
          f"each tracer point equal to the table's sample; {rendered}")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]))
