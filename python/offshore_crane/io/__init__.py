"""Everything the package writes: the guarded, atomic file writes (:mod:`.files`) every output
goes through, the output folder with its manifest, and the registry of run-data writers."""
