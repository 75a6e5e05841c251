"""Boolean networks as a LEAD1 domain: reading ``.bnet``/``.net`` files and their
transitions (:mod:`lead1.networks.bnet`), learned trees read as update functions
(:mod:`lead1.networks.functions`). docs/networks.md."""
