"""Built-in plugin: drake."""
