"""Roads: displacement PSDs of road profiles (:mod:`.psd`: power law, ISO 8608 classes, tables)."""
