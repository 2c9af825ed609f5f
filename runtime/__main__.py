# SPDX-License-Identifier: MIT
"""``python -m ancfpipe``: the same command line as ``ancfpipe``."""

import sys

from .cli import main

sys.exit(main())
