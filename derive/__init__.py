# SPDX-License-Identifier: MIT
"""Symbolic stage of ancfpipe: SymPy derives the element terms and emits C and Markdown.

Stages (run by ``python -m ancfpipe.derive``, i.e. ``make generate``):

1. ``params``     one table of the dimensionless parameters (eq. 4);
2. ``shape``      cubic Hermite shape functions S, S', S'' of the 2-node planar ANCF element;
3. ``kinematics`` r', r'', stretch, Green strain and signed curvature (A.4, A.9);
4. ``energies``   kinetic energies T, T' and strain energy U_el per unit reference length (A.5, A.6, A.8);
5. ``lagrange``   the terms of the extended Lagrange equation (1) and the element kernels;
6. ``variants``   specialisations (straight reference, no flow, no excitation);
7. ``emit_c`` / ``emit_md`` / ``manifest``  the committed C, the audit trail and the manifest.

Nothing in the runtime imports this package.
"""
