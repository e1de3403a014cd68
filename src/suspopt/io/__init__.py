"""Input and output that knows the package's concepts: measured road profiles
(:mod:`.profiles`), a plan as GeoJSON (:mod:`.geojson`), a streamed sweep opened as a
Dataset (:func:`.tables.open_sweep`).  The file-format utilities (atomic writes, tables
with units, TOML, table rows, interrupts) are in :mod:`suspopt.files`, below the models;
``suspopt.io.atomic``, ``.tables``, ``.toml``, ``.signals`` and ``.route_tables`` re-export
them.  The numerical core never imports this package."""
