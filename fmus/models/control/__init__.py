"""The control laws, FMI-free: modes (:mod:`.modes`), the law interface (:mod:`.law`), the
generic Riccati and integrator algebra (:mod:`.riccati`, no plant code), the laws
(:mod:`.tracker`, :mod:`.integral_action`, :mod:`.sliding_mode`) and the catalog that builds
each law for its plant (:mod:`.catalog`)."""
