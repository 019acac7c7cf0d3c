"""``python -m cpgwalk.reproduce``."""

from . import main

raise SystemExit(main())
