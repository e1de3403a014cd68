"""Matplotlib figures of results (drawing only): :mod:`.figures`; the half car's in
:mod:`.model_section`; the page style they share (one column, legible on a phone) in
:mod:`.style`, horizontal bar panels in :mod:`.bars`."""
