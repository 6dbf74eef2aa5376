"""Analysis of results: spectra, attenuation. Every analysis returns a data object with .plot()."""
from cpva_mbs.analysis.attenuation import Attenuation, OrderAttenuation, attenuation
from cpva_mbs.analysis.spectrum import Spectrum, base_order, order_key, spectrum, spectrum_of, steady_window

__all__ = [
    "Attenuation",
    "OrderAttenuation",
    "attenuation",
    "Spectrum",
    "base_order",
    "order_key",
    "spectrum",
    "spectrum_of",
    "steady_window",
]
