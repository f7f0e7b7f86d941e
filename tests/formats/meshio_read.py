#!/usr/bin/python3
"""Reads a mesh file coadapt wrote with meshio (Debian python3-meshio), an
independent reader of medit, Gmsh and VTU, and checks its counts and volume.

    meshio_read.py FILE N_POINTS CELL_TYPE N_CELLS MEASURE

CELL_TYPE is triangle or tetra; MEASURE the total area or volume of those
cells. Exit status 0 when everything matches, 1 otherwise (with the reason).
"""
import sys

import meshio
import numpy as np


def main():
    path, n_points, cell_type, n_cells, measure = sys.argv[1], int(sys.argv[2]), sys.argv[3], int(sys.argv[4]), float(sys.argv[5])
    m = meshio.read(path)
    if len(m.points) != n_points:
        sys.exit(f"{path}: {len(m.points)} points, expected {n_points}")
    cells = np.concatenate([c.data for c in m.cells if c.type == cell_type]) if any(c.type == cell_type for c in m.cells) else np.zeros((0, 3), int)
    if len(cells) != n_cells:
        sys.exit(f"{path}: {len(cells)} {cell_type} cells, expected {n_cells}")
    p = m.points if m.points.shape[1] == 3 else np.hstack([m.points, np.zeros((len(m.points), 1))])
    if cell_type == "triangle":
        a, b, c = p[cells[:, 0]], p[cells[:, 1]], p[cells[:, 2]]
        total = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    else:
        a, b, c, d = (p[cells[:, k]] for k in range(4))
        total = np.abs(np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a)).sum() / 6
    if abs(total - measure) > 1e-9 * max(1.0, abs(measure)):
        sys.exit(f"{path}: measure {total}, expected {measure}")
    print(f"{path}: {len(m.points)} points, {len(cells)} {cell_type}, measure {total:.12g}: ok")


main()
