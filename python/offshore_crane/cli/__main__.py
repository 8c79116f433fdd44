"""``python -m offshore_crane.cli``: the ``offshore-crane`` command."""

import sys

from . import main

sys.exit(main())
