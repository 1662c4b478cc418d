"""fwav_ident.models."""
