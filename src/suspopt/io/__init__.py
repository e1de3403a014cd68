"""Input and output: TOML files (:mod:`.toml`), tables to Parquet/CSV (:mod:`.tables`),
atomic files and folders (:mod:`.atomic`), interrupts as one exception (:mod:`.signals`).
The numerical core never imports this package's writers."""
