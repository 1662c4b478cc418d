"""fwav_ident.synth."""
