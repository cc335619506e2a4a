"""`python -m tools.docs`: write the generated pages (see tools/docs/pages.py)."""

import sys

from tools.docs.pages import main

sys.exit(main())
