"""``python -m pipeline`` is ``mrmorph``."""

import sys

from .cli import main

sys.exit(main())
