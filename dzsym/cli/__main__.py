"""``python -m dzsym.cli``: the same as the ``dzsym`` command."""

import sys

from dzsym.cli import main

sys.exit(main())
