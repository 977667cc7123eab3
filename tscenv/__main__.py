"""Allow ``python -m tscenv``."""

import sys

from tscenv.cli import main

sys.exit(main())
