"""``python -m policies.report``: the same as ``mjhot report``."""

import sys

from policies.report import main

sys.exit(main())
