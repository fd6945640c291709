"""Exchange with other co-simulation tools, apart from the core: SSP 1.0 export
(:mod:`~cosim.interop.ssp`) and import (:mod:`~cosim.interop.ssp_import`), and libcosim as the
second, independent master (:mod:`~cosim.interop.libcosim`)."""
