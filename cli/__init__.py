"""The toeid command-line interface (installed as ``toeid_cli``)."""

__all__: list[str] = []
