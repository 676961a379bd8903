"""Built-in plugin: genetic."""
