"""Models: the LinearModel contract (:mod:`.linear`) that every vehicle model meets."""
