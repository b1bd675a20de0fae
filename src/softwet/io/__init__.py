"""Input and output: atomic files and strict JSON, NetCDF results by one rule, TOML configuration.

``read_netcdf`` and ``write_netcdf`` (softwet.io.netcdf) load xarray on first use.
"""

from softwet.lazy import lazy_exports

__all__ = ["read_netcdf", "write_netcdf", "with_si"]
__getattr__ = lazy_exports(__name__, {"read_netcdf": "netcdf", "write_netcdf": "netcdf",
                                      "with_si": "netcdf"})
