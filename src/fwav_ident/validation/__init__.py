"""fwav_ident.validation."""
