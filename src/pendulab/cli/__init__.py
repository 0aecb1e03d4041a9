"""The ``pendulab`` command line: one module per command (see :mod:`.main`)."""
