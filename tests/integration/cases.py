# SPDX-License-Identifier: MIT
"""Models of the benchmark cases (built in code so each test states its own mesh)."""

from __future__ import annotations

import numpy as np
from ancfpipe import units
from ancfpipe.geometry import l_pipe, paper_l_pipe, straight_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.supports import Support

TABLE1 = units.Physical(E=210e9, rho_pipe=7800.0, rho_fluid=0.0, d_outer=0.1, d_inner=0.09)
TABLE1_L = 0.9 + 0.9 + 0.127 * np.pi / 2


def l_geometry(per: int) -> str:
    """The paper's L-pipe (L = 1) with ``per`` elements per segment as a scene's [geometry]
    table (coarse ones keep the command-line tests to about a second each)."""
    return f"""\
[geometry]
heading = -90.0
segments = [
  {{ kind = "straight", length = 0.3333333333333333, elements = {per} }},
  {{ kind = "arc", radius = 0.21220659078919377, angle = 90.0, elements = {per} }},
  {{ kind = "straight", length = 0.3333333333333333, elements = {per} }},
]
"""


def forced_l_pipe(per: int, d0: float, omega: float, u: float = 5.0) -> str:
    """The L-pipe of ``l_geometry(per)`` with the paper's beta = 0.5, Pi0 = 1e4, the flow u
    and a base excitation d0 sin(omega t) along X, as the start of a scene's TOML."""
    return l_geometry(per) + f"""[parameters]
beta = 0.5
Pi0 = 1e4
u = {u!r}
[excitation]
d0 = {d0!r}
omega = {omega!r}
"""


#: 2 + 2 + 2 elements: statics in a fraction of a second.
COARSE_L_GEOMETRY = l_geometry(2)


def straight_cantilever(beta: float, elements: int = 12, **kw) -> Model:
    """A clamped-free straight pipe of unit length (Pi0 = 1e4), with the flow kernels."""
    return Model(straight_pipe(1.0, elements), (Support(0, "clamped"),),
                 Parameters(beta=beta, Pi0=1e4, **kw), flow=True)


def l_cantilever(beta: float = 0.5, per_segment: int = 4, **kw) -> Model:
    """The paper's clamped L-pipe (Pi0 = 1e4), with flow; with the base kernels if d0 is given."""
    return Model(paper_l_pipe(per_segment), (Support(0, "clamped"),),
                 Parameters(beta=beta, Pi0=1e4, **kw), flow=True, base=kw.get("d0", 0) != 0)


def pinned_pinned(beta: float = 0.5, elements: int = 12) -> Model:
    """A straight pipe of unit length pinned at both ends (Pi0 = 1e4), with flow."""
    pipe = straight_pipe(1.0, elements)
    return Model(pipe, (Support(0, "pinned"), Support(pipe.tip_node, "pinned")),
                 Parameters(beta=beta, Pi0=1e4), flow=True)


def table1(per_straight: int = 8, per_arc: int = 4) -> Model:
    """The clamped L-pipe of Table 1 (steel, empty: beta = 0) made dimensionless by its length."""
    d = units.to_dimensionless(TABLE1, TABLE1_L)
    pipe = l_pipe(0.9 / TABLE1_L, 0.127 / TABLE1_L, 0.9 / TABLE1_L,
                  elements=(per_straight, per_arc, per_straight))
    return Model(pipe, (Support(0, "clamped"),), Parameters(beta=0.0, Pi0=d.Pi0))
