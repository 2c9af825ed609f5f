# SPDX-License-Identifier: MIT
"""ancfpipe: nonlinear statics, stability and dynamics of planar pipes conveying fluid (ANCF)."""

import os as _os

# One BLAS thread unless the user says otherwise. ancfpipe's dense problems are small (a few
# hundred unknowns), where threaded BLAS gains nothing and, beside the process-pool sweeps or
# any other load, oversubscribes the cores: a 12-element stability scan 0..12 took 0.44 s with
# one thread and 9.4 s with OpenBLAS's default on this 2-core machine under load. Effective only
# if NumPy is not imported yet (the command line, sweep workers); set OPENBLAS_NUM_THREADS to
# choose.
_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .version import __version__  # noqa: E402 (after the BLAS setting)

__all__ = ["__version__", "load"]


def load(path):
    """Read and validate a scene file: ``ancfpipe.load(path).run()`` (results.Case)."""
    from .results import Case  # the analyses load with the first scene, not with the package

    return Case.load(path)
