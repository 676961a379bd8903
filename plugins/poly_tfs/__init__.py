"""Built-in plugin: poly_tfs."""
