"""Examples shipped with uavswarm (importable from the repository root: ``examples.plugin``)."""
