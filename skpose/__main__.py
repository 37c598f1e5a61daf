"""``python -m skpose``: the same as the ``skpose`` command (see ``skpose --help``)."""

from ._cli import main

raise SystemExit(main())
