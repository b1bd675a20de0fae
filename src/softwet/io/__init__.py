"""Input and output: atomic files and strict JSON, NetCDF results by one rule, TOML configuration.

``read_netcdf`` and ``write_netcdf`` (softwet.io.netcdf) load xarray on first use.
"""

from typing import Any

__all__ = ["read_netcdf", "write_netcdf"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from softwet.io import netcdf

        return getattr(netcdf, name)
    raise AttributeError(f"module 'softwet.io' has no attribute {name!r}")
