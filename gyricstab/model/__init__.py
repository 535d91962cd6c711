"""What the user describes, imported only downward within the layer:

``system`` (the frozen dataclasses) uses ``paths`` (the parameter-path language) and
``tables`` (a system's TOML tables), which use ``toml`` (the format) and ``files`` (bounded
reads, atomic writes); ``presets`` (families, shipped systems) and ``io`` (system files) build
on ``system``; ``spec`` (sweep specifications) on all of them."""
