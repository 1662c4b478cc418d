"""fwav_ident.signal."""
