"""Metrics: ISO 2631-1 frequency weightings and exposures (:mod:`.iso2631`), and the
weighted values of measured time signals (:mod:`.iso2631_time`)."""
