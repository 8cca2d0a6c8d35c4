"""FMI co-simulation: blockbridge plants as FMUs (export_fmu)."""

from blockbridge.fmi.export import FMI_VERSIONS, PLANT_KINDS, PLATFORMS, export_fmu, runtime_dir

__all__ = ["FMI_VERSIONS", "PLANT_KINDS", "PLATFORMS", "export_fmu", "runtime_dir"]
