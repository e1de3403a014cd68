"""File formats that know nothing of the package's concepts, below the models in the data
flow: atomic files and folders (:mod:`.atomic`), interrupts deferred around them
(:mod:`.signals`), tables with units in Parquet/CSV/JSON (:mod:`.tables`), TOML
(:mod:`.toml`) and the rows of CSV/Parquet/GeoJSON tables (:mod:`.rows`).  Any layer may
use them; they import only :mod:`suspopt.errors` (and ``suspopt.__version__`` for the
files' signature)."""
