"""What the user describes: the system's frozen dataclasses, parameter paths, TOML files,
presets and sweep specifications."""
