"""The foundation every layer may use: errors, units, options and limits, the version, math
backends, atomic file I/O and signal windows. Imports nothing else of cpva_mbs."""
