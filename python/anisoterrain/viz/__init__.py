"""Pictures: matplotlib figures (``plot``) and the self-contained 3D viewer (``view``)."""
