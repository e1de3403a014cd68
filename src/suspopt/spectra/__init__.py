"""Spectra of any linear model: the modal (residue) form of H(j omega) (:mod:`.modal`)."""
