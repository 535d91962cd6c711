"""What the user describes, imported only downward within the layer:

``system`` (the frozen dataclasses) uses ``values`` (the check of one number, vector or name:
type and range), ``paths`` (the parameter-path language) and ``tables`` (a system's TOML
tables), which use ``toml`` (the format) and ``files`` (bounded reads, atomic writes);
``presets`` (families, shipped systems) and ``io`` (system files) build on ``system``;
``spec`` (sweep specifications) on all of them, and ``status`` (the vocabulary of a sweep
point's status) on none."""
