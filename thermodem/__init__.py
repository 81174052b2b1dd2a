"""thermodem: thermal stress in granular materials, analytical (eq. 14) and DEM."""

__version__ = "0.2.3"
