"""tosscatch.sim."""
