"""fwav_ident.fitting."""
