"""An example mechval plugin: the scenario ``harmonic`` and the engine ``leapfrog``."""
