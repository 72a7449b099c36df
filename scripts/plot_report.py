#!/usr/bin/env python3
"""Draws the demo report's figures with matplotlib from what stm_evaluate writes into OUT:

  trajectory.csv             -> trajectory.png: top view (x, y in m), camera height and position error over
                                time, estimate and ground truth with a legend
  terrain_height.pfm, terrain_cost.pfm, terrain_error.pfm, terrain_grid.csv
                             -> terrain_height.png, terrain_cost.png, terrain_error.png: the maps in the
                                map frame (x, y in m, +y up) with colour bars in their units

Usage: plot_report.py OUT
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")  # no display on a robot or in CI
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_pfm(path):
    """A grey PFM as written by OpenCV (Middlebury: bottom-up rows); inf (unknown) becomes NaN. Row 0 of the
    returned array is the grid's row 0 (y smallest)."""
    with open(path, "rb") as f:
        if f.readline().strip() != b"Pf":
            raise ValueError(path + ": not a grey PFM")
        width, height = (int(v) for v in f.readline().split())
        scale = float(f.readline())
        data = np.fromfile(f, dtype="<f4" if scale < 0 else ">f4", count=width * height)
    image = np.flipud(data.reshape(height, width))  # file rows are bottom-up: back to image rows
    image = np.where(np.isfinite(image), image, np.nan)
    return image


def plot_trajectory(out):
    path = os.path.join(out, "trajectory.csv")
    if not os.path.exists(path):
        return False
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if len(rows) < 2:
        return False
    col = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    fig, (top, height, error) = plt.subplots(1, 3, figsize=(15, 4.5), constrained_layout=True)
    top.plot(col["true_x_m"], col["true_y_m"], color="tab:green", linewidth=2.5, label="ground truth")
    top.plot(col["est_x_m"], col["est_y_m"], color="tab:red", linewidth=1.2, label="estimate (mapping/pose)")
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)")
    top.set_title("camera path, top view (first poses aligned)")
    top.legend(loc="best")
    top.grid(True, alpha=0.3)
    height.plot(col["t_s"], col["true_z_m"], color="tab:green", linewidth=2.5, label="ground truth")
    height.plot(col["t_s"], col["est_z_m"], color="tab:red", linewidth=1.2, label="estimate")
    height.set_xlabel("time (s)")
    height.set_ylabel("camera height z (m)")
    height.set_title("camera height")
    height.legend(loc="best")
    height.grid(True, alpha=0.3)
    error.plot(col["t_s"], 1000.0 * col["error_m"], color="tab:blue", label="|estimate - truth|")
    rmse = 1000.0 * np.sqrt(np.mean(col["error_m"] ** 2))
    error.axhline(rmse, color="tab:gray", linestyle="--", label="ATE (RMSE) %.1f mm" % rmse)
    error.set_xlabel("time (s)")
    error.set_ylabel("position error (mm)")
    error.set_title("position error over time")
    error.legend(loc="best")
    error.grid(True, alpha=0.3)
    fig.savefig(os.path.join(out, "trajectory.png"), dpi=100)
    plt.close(fig)
    return True


def plot_map(out, name, title, unit_label, cmap, scale=1.0, vmin=None, vmax=None, unknown_from=None,
             unknown=("#b8b8b8", "grey")):
    pfm = os.path.join(out, name + ".pfm")
    grid_path = os.path.join(out, "terrain_grid.csv")
    if not (os.path.exists(pfm) and os.path.exists(grid_path)):
        return False
    with open(grid_path) as f:
        grid = next(csv.DictReader(f))
    x0, y0, res = float(grid["origin_x_m"]), float(grid["origin_y_m"]), float(grid["resolution_m"])
    image = scale * read_pfm(pfm)
    if unknown_from:  # the cost image gives unknown cells the planner's cost: take them from the height map
        image[np.isnan(read_pfm(os.path.join(out, unknown_from + ".pfm")))] = np.nan
    rows, cols = image.shape
    colours = plt.get_cmap(cmap).copy()
    colours.set_bad(unknown[0])  # unknown cells
    fig, ax = plt.subplots(figsize=(6.5, 5.5), constrained_layout=True)
    shown = ax.imshow(np.ma.masked_invalid(image), origin="lower", cmap=colours, vmin=vmin, vmax=vmax,
                      extent=(x0, x0 + cols * res, y0, y0 + rows * res), interpolation="nearest")
    ax.set_xlabel("x in map (m)")
    ax.set_ylabel("y in map (m)")
    ax.set_title(title + " (unknown: %s)" % unknown[1])
    fig.colorbar(shown, ax=ax, label=unit_label)
    fig.savefig(os.path.join(out, name + ".png"), dpi=100)
    plt.close(fig)
    return True


def main(argv):
    if len(argv) != 2:
        sys.stderr.write(__doc__)
        return 2
    out = argv[1]
    drawn = [plot_trajectory(out),
             plot_map(out, "terrain_height", "height map", "height (m)", "viridis"),
             plot_map(out, "terrain_cost", "foothold cost map", "cost (0 free .. 100 forbidden)", "magma_r", 1.0, 0, 100,
                      unknown_from="terrain_height"),
             plot_map(out, "terrain_error", "height error against the scene", "error (mm)", "coolwarm", 1000.0, -50, 50,
                      unknown=("black", "black"))]
    names = ["trajectory.png", "terrain_height.png", "terrain_cost.png", "terrain_error.png"]
    print("plot_report.py: " + ", ".join(n + (" drawn" if d else " (no data)") for n, d in zip(names, drawn)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
