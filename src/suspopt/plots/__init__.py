"""Matplotlib figures of results (drawing only): :mod:`.figures`; the half car's in
:mod:`.half_car`."""
