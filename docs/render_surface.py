"""Renders the swept surface of the small grains (figure 13's release, 30:70) from the VTK series
that `cargo run --release` writes, with its highlighted paths and end-time line, as pyvista
(VTK) draws it: docs/surface-pyvista.png. Usage: python3 docs/render_surface.py
"""
import pyvista as pv

folder = "output/fig13-paths-30-70/vtk"
pl = pv.Plotter(off_screen=True, window_size=(1200, 700))
surface = pv.read(f"{folder}/surface-small.vtp")
pl.add_mesh(surface, scalars="depth", cmap="viridis", opacity=0.85,
            scalar_bar_args={"title": "depth z"})
lines = pv.read(f"{folder}/lines-small.vtp")
colours = ["magenta", "yellow", "cyan", "white", "green", "orange", "red"]
for kind in range(7):
    part = lines.extract_cells(lines.cell_data["kind"] == kind)
    pl.add_mesh(part, color=colours[kind], line_width=3 if kind < 5 else 2)
tracers = pv.read(f"{folder}/tracers-001000.vtp")
small = tracers.extract_points(tracers.point_data["species"] == 1, adjacent_cells=False)
pl.add_mesh(small, color="black", point_size=4, render_points_as_spheres=True)
pl.set_background("lightgray")
pl.camera_position = [(-6.0, -5.0, 4.0), (4.0, 0.9, 0.5), (0.0, 0.0, 1.0)]
pl.add_text("small grains, 30:70, t = 0 ... 20: swept surface (depth), paths, end line, tracers at t = 20",
            font_size=10)
pl.screenshot("docs/surface-pyvista.png")
print("wrote docs/surface-pyvista.png")
