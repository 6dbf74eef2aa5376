"""Analysis of results: spectra, attenuation. Every analysis returns a data object with .plot()."""
from cpva_mbs.analysis.attenuation import Attenuation, OrderAttenuation, attenuation
from cpva_mbs.analysis.contact_events import ContactEvents, contact_events
from cpva_mbs.analysis.operating_map import OperatingMap
from cpva_mbs.analysis.run_up import RunUpEvent, RunUpOrderMap, RunUpOrders, run_up_events, run_up_order_map, run_up_orders
from cpva_mbs.analysis.spectrum import Spectrum, base_order, order_key, spectrum, spectrum_of, steady_window

__all__ = [
    "Attenuation",
    "OrderAttenuation",
    "attenuation",
    "ContactEvents",
    "contact_events",
    "OperatingMap",
    "RunUpEvent",
    "RunUpOrderMap",
    "RunUpOrders",
    "run_up_events",
    "run_up_order_map",
    "run_up_orders",
    "Spectrum",
    "base_order",
    "order_key",
    "spectrum",
    "spectrum_of",
    "steady_window",
]
