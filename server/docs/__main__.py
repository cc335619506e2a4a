"""`python -m server.docs`: write the generated pages (see server/docs/pages.py)."""

import sys

from server.docs.pages import main

sys.exit(main())
