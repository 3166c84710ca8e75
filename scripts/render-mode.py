#!/usr/bin/env python3
"""Render a mode shape from the ParaView files of `flexwing modes --vtk`, off-screen, to a PNG.

Draws the undeformed ribbon (reference.vtu) in grey and two phases of one mode's animation
(modeNN_PP.vtu) half a period apart: the one of the largest displacement, opaque, and the
opposite one, translucent, coloured by the magnitude of the displacement.

Run (from the repository root; pyvista brings VTK's wheel, which renders off-screen with
OSMesa or EGL where there is no display; on a machine without either, install Debian's
`libosmesa6` or run under `xvfb-run`):

    python3 -m venv /tmp/render-venv && /tmp/render-venv/bin/pip install pyvista
    cargo run --release -p flexwing-cli -- modes --count 4 --vtk --out out/modes
    /tmp/render-venv/bin/python scripts/render-mode.py out/modes 3 docs/images/patil-torsion-mode.png

Arguments: the output folder of `modes --vtk`, the mode number (as in its table), the PNG to
write. The mode's frequency and scale are read from the files' field data.
"""

import sys
from pathlib import Path

import pyvista as pv


def main() -> None:
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    folder, mode, png = Path(sys.argv[1]), int(sys.argv[2]), Path(sys.argv[3])
    stem = f"mode{mode:02d}"
    frames = sorted(folder.glob(f"{stem}_*.vtu"))
    if not frames:
        sys.exit(f"no {stem}_*.vtu in {folder}: run `flexwing modes --vtk` first")
    reference = pv.read(folder / "reference.vtu")
    meshes = [pv.read(f) for f in frames]
    # The phase of the largest ribbon displacement, and the opposite one (half a period on).
    norms = [float((m.point_data["displacement"] ** 2).sum(axis=1).max() ** 0.5) for m in meshes]
    peak = max(range(len(meshes)), key=lambda k: norms[k])
    opposite = (peak + len(meshes) // 2) % len(meshes)
    pv.OFF_SCREEN = True
    plotter = pv.Plotter(off_screen=True, window_size=(1600, 900))
    plotter.set_background("white")
    plotter.add_mesh(reference.extract_cells_by_type(pv.CellType.QUAD), color="lightgrey",
                     opacity=0.5, show_edges=True, edge_color="grey", label="undeformed")
    bar = {"title": "|displacement| [m]", "color": "black", "fmt": "%.2f"}
    for k, opacity in [(opposite, 0.45), (peak, 1.0)]:
        plotter.add_mesh(
            meshes[k].extract_cells_by_type(pv.CellType.QUAD),
            scalars="displacement",
            clim=(0.0, norms[peak]),
            cmap="viridis",
            show_edges=True,
            edge_color="black",
            opacity=opacity,
            scalar_bar_args=bar,
        )
    field = meshes[0].field_data
    omega = float(field["frequency_rad_s"][0])
    plotter.add_text(
        f"{stem}, {omega:.3f} rad/s: two phases half a period apart over the undeformed "
        f"ribbon (grey)\nscaled to a largest node rotation of "
        f"{float(field['peak_rotation'][0]):.2f} rad and node displacement of "
        f"{float(field['peak_displacement_m'][0]):.2f} m",
        font_size=12,
        color="black",
    )
    # From outboard of the tip, behind and a little above it, looking along the span toward
    # the root: the sections' twist shows as the angle between the ribbons.
    plotter.view_vector((0.9, -0.45, 0.3), viewup=(0.0, 0.0, 1.0))
    plotter.reset_camera()
    plotter.camera.zoom(1.5)
    plotter.show_axes()
    png.parent.mkdir(parents=True, exist_ok=True)
    plotter.screenshot(str(png))
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
