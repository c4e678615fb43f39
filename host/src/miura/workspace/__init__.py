"""Monte Carlo workspaces, the largest enclosable object, and the sensitivity study (model.md section 7).

Modules, one concern each:

- ``grid``        occupancy grids: binning points to cells, area/volume with an edge correction
- ``engine``      threads over cache-sized chunks with preallocated per-thread buffers
- ``kernels``     per-thread workers: draw (beta1, beta2[, phi]), FK (miura.model.kinematics), bin
- ``montecarlo``  planar / spatial / gripper runs with a convergence table
- ``boundary``    the exact outline (FK along the box edges): area, Pappus volume, reach
- ``enclosure``   the largest sphere the three fingers can enclose (cage) or touch with their tips
- ``variants``    design variants for fn, fL, fr, bR
- ``sensitivity`` workspace figures against one parameter
- ``plots``       PNG figures (the paper's Figs. 5 and 6)

Definitions used throughout:

- A *sample* is one uniform draw on the folding box [beta_min, beta_max]^2 (plus a uniform azimuth
  phi in [0, 2 pi) for the spatial workspace), mapped with FK and marked in an occupancy grid.
- The *planar workspace* is the image of the box in the bending plane (x lateral, y axial); the
  *spatial workspace* is the solid swept by it about the base axis; the *gripper workspace* is the
  three fingers' tip sets in the gripper frame, each in its finger's radial plane.
- *Area / volume* is the occupied measure with boundary cells (an occupied cell with an empty
  neighbour, diagonals included) counted at one half. Its reference is exact: the shoelace area of
  the outline, and Pappus' theorem on the outline's x >= 0 half for the volume.
- The *largest enclosed object* is defined in ``enclosure``: a sphere on the gripper axis that the
  three fingers (same pose) cage, overhanging it, without penetration, palm or finger collision.
"""

from __future__ import annotations
