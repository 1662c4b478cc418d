"""fwav_ident.plotting."""
