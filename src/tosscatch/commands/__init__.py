"""Subcommands of the ``tosscatch`` CLI, one module each (imported lazily by ``cli``)."""
