"""Turn the slave classes of :mod:`fmus.slaves` into valid FMI 2.0 co-simulation FMUs."""
