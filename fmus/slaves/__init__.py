"""pythonfmu slave classes: the FMI face of the models in :mod:`fmus.models`."""
