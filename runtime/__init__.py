# SPDX-License-Identifier: MIT
"""ancfpipe: nonlinear statics, stability and dynamics of planar pipes conveying fluid (ANCF)."""

__version__ = "0.1.0"
