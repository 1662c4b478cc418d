"""fwav_ident.simulation."""
