"""fwav_ident.pipeline."""
