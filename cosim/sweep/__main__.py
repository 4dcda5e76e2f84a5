"""``python -m rotorcosim.cosim.sweep``: the sweep command line."""

from . import main

raise SystemExit(main())
