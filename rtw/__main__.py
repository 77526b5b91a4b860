"""``python -m rtw``: the command line of :mod:`rtw.cli`."""

from rtw.cli import main

raise SystemExit(main())
