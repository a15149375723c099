"""Magnet elastic element (SPEC section 2): geometry, pair forces, slice model, 3-D check."""
