"""Independent re-derivations the tests compare the package against (not part of tdcr)."""
